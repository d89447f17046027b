// Fuzz target: the strict rawlog reader (amm::io::readRawlog) and the dataset
// loader on top of it (amm::data::loadRawlog), on arbitrary bytes (plain or
// gz; MRPT decompresses). Acceptable outcomes: a result, or InputError.
// Anything else -- a crash, another exception escaping, a sanitizer report --
// is a bug.
#include <cstdint>

#include "amm/app/Cli.h"
#include "amm/data/Dataset.h"
#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const bool registered = (amm::app::registerAllClasses(), true);
    (void)registered;
    const std::string& path = amm::fuzz::writeInput(data, size, ".rawlog");
    try
    {
        const auto objs = amm::io::readRawlog(path);
        (void)objs;
    }
    catch (const amm::InputError&)
    {
    }
    try
    {
        const auto ds = amm::data::loadRawlog(path);
        (void)ds;
    }
    catch (const amm::InputError&)
    {
    }
    return 0;
}
