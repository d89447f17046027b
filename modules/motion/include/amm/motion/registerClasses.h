#pragma once

namespace amm::motion
{
/// Registers the motion module's rawlog classes with MRPT (idempotent). The
/// shared library also registers them when it is loaded (rawlog-edit -p).
void registerClasses();
}  // namespace amm::motion
