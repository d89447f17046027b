#pragma once

namespace amm::sonar
{
/// Registers the sonar module's rawlog classes with MRPT (idempotent). The
/// shared library also registers them when it is loaded (rawlog-edit -p).
void registerClasses();
}  // namespace amm::sonar
