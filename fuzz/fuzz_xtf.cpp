// Fuzz target: the hand-written XTF reader (amm::sonar::parseXtf, the
// in-memory core of readXtf) on arbitrary bytes. Acceptable: a result or
// InputError; anything else is a bug. The parsed pings are walked so that
// wrong sizes show up under ASan.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "amm/config/InputError.h"
#include "amm/sonar/XtfReader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::vector<uint8_t> bytes(data, data + size);
    try
    {
        const auto f = amm::sonar::parseXtf(bytes, "fuzz.xtf");
        volatile uint64_t sum = 0;
        for (const auto& p : f.pings)
        {
            for (auto s : p.port) sum = sum + s;
            for (auto s : p.stbd) sum = sum + s;
        }
    }
    catch (const amm::InputError&)
    {
    }
    return 0;
}
