// The project's exception for bad user input (INI, rawlog, data files, command line).
#pragma once

#include <stdexcept>
#include <string>

namespace amm
{
/// Bad input from the user. The message names the file (and line, record or
/// byte offset), the key or field, the value found and what was expected.
class InputError : public std::runtime_error
{
   public:
    using std::runtime_error::runtime_error;
};

}  // namespace amm
