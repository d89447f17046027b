// Regressions found by the fuzzers (fuzz/): each committed input must end in
// InputError, never a crash or another exception type.
#include <gtest/gtest.h>

#include <string>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/io/Rawlog.h"

using namespace amm;

namespace
{
std::string regression(const std::string& target, const std::string& file)
{
    return std::string(AMM_SOURCE_DIR) + "/fuzz/regressions/" + target + "/" + file;
}
}  // namespace

TEST(IoRobustness, CorruptGzipStreamIsAnInputError)
{
    // gzread() returned -1, which arrived as SIZE_MAX bytes read: memcpy of -1 bytes.
    try
    {
        io::readRawlog(regression("rawlog", "corrupt-gzip-stream.rawlog.gz"));
        FAIL() << "expected InputError";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("corrupt compressed data"), std::string::npos) << e.what();
    }
}

TEST(IoRobustness, MalformedMrptIniSyntaxIsAnInputError)
{
    // MRPT's $env{...} expansion threw std::runtime_error ("internal error", exit 1).
    for (const char* f : {"mrpt-env-unclosed.ini", "mrpt-env-unclosed-found-by-fuzzer.ini"})
    {
        const std::string path = regression("ini", f);
        try
        {
            config::IniReader r(path);
            FAIL() << f << ": expected InputError";
        }
        catch (const InputError& e)
        {
            // The fuzzer's file also repeats [simulation]; that refusal comes first, and is as good.
            const std::string expected =
                std::string(f) == "mrpt-env-unclosed.ini" ? path + ": malformed configuration file" : path + ":";
            EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0u) << e.what();
        }
    }
    EXPECT_THROW(config::IniReader::fromText("[a]\nb = $env{X\n", "text"), InputError);
}

TEST(IoRobustness, NulByteInIniIsAnInputError)
{
    // MRPT stopped at the NUL and ignored the rest of the file silently.
    const std::string path = regression("ini", "nul-byte-truncates-and-default-pose-outside-world.ini");
    try
    {
        config::IniReader r(path);
        FAIL() << "expected InputError";
    }
    catch (const InputError& e)
    {
        EXPECT_NE(std::string(e.what()).find("NUL byte"), std::string::npos) << e.what();
    }
    const char text[] = "[a]\nb = 1\0\nc = 2\n";
    EXPECT_THROW(config::IniReader::fromText(std::string(text, sizeof text - 1), "text"), InputError);
}

TEST(IoRobustness, HugeContainerCountsAreAnInputErrorBeforeMrptAllocates)
{
    // MRPT sizes the deque of a CActionCollection / CSensoryFrame from the
    // count in the file before reading an element: these two fuzzer inputs made
    // it allocate 5 GB and 15.7 GB before failing. The reader now checks the
    // count against the bytes left first; this test would take minutes (or
    // exhaust memory) without the check.
    for (const char* f : {"mrpt-actioncollection-huge-count.rawlog", "mrpt-sensoryframe-huge-count.rawlog"})
    {
        try
        {
            io::readRawlog(regression("rawlog", f));
            ADD_FAILURE() << f << ": expected InputError";
        }
        catch (const InputError& e)
        {
            EXPECT_NE(std::string(e.what()).find("corrupt count"), std::string::npos) << f << ": " << e.what();
        }
    }
}
