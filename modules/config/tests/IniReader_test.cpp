#include "amm/config/IniReader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <mrpt/config/CConfigFileBase.h>

using amm::config::Bounds;
using amm::config::IniReader;
using amm::InputError;

namespace
{
std::string errorOf(const std::function<void()>& f)
{
    try
    {
        f();
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(IniReader, StrictNumbers)
{
    auto ini = IniReader::fromText("[a]\nx = 0.5\ny = abc\nz = 1.5junk\nn = 12\nm = 1e400\nq = nan\nc = 2 // comment\n",
                                   "f.ini");
    EXPECT_EQ(ini.getDouble("a", "x", 0), 0.5);
    EXPECT_EQ(errorOf([&] { ini.getDouble("a", "y", 0); }), "f.ini: [a] y = abc: expected a finite number");
    EXPECT_EQ(errorOf([&] { ini.getDouble("a", "z", 0); }), "f.ini: [a] z = 1.5junk: expected a finite number");
    EXPECT_EQ(ini.getInt("a", "n", 0), 12);
    EXPECT_FALSE(errorOf([&] { ini.getDouble("a", "m", 0); }).empty());
    EXPECT_FALSE(errorOf([&] { ini.getDouble("a", "q", 0); }).empty());
    EXPECT_EQ(ini.getDouble("a", "c", 0), 2.0);
    EXPECT_EQ(ini.getDouble("a", "missing", 7.0), 7.0);
}

TEST(IniReader, BoundsMessages)
{
    auto ini = IniReader::fromText("[pf]\nbeta = 1.5\nn = 0\n", "t.ini");
    EXPECT_EQ(errorOf([&] { ini.getDouble("pf", "beta", 0.5, Bounds::openClosed(0, 1)); }),
              "t.ini: [pf] beta = 1.5: must be in (0, 1]");
    EXPECT_EQ(errorOf([&] { ini.getInt("pf", "n", 1, 1); }), "t.ini: [pf] n = 0: must be >= 1");
}

TEST(IniReader, UnknownKeysAndSections)
{
    auto ini = IniReader::fromText("[pf]\nparticles = 10\nparticels = 5\n[other]\nk = 1\n", "t.ini");
    ini.getInt("pf", "particles", 1);
    EXPECT_EQ(errorOf([&] { ini.checkUnknown(); }), "t.ini: [other]: unknown section");
    ini.claimSection("other");
    ini.getInt("other", "k", 0);
    EXPECT_EQ(errorOf([&] { ini.checkUnknown(); }), "t.ini: [pf] particels = 5: unknown key in this section");
}

TEST(IniReader, OverridesAndEnums)
{
    auto ini = IniReader::fromText("[pf]\nresampling = systematic\n", "t.ini");
    ini.applyOverride("pf.resampling=residual");
    ini.applyOverride("motion.a_Vv = 0.5");
    enum class R { systematic, residual };
    EXPECT_EQ(ini.getEnum("pf", "resampling", R::systematic, {{"systematic", R::systematic}, {"residual", R::residual}}),
              R::residual);
    EXPECT_EQ(ini.getDouble("motion", "a_Vv", 0), 0.5);
    EXPECT_THROW(ini.applyOverride("novalue"), InputError);
    ini.applyOverride("pf.resampling=bogus");
    EXPECT_EQ(errorOf([&] { ini.getEnum("pf", "resampling", R::systematic, {{"systematic", R::systematic}}); }),
              "--set pf.resampling=bogus: must be one of: systematic");
}

TEST(IniReader, MissingFile)
{
    EXPECT_EQ(errorOf([] { IniReader r("/nonexistent/x.ini"); }), "/nonexistent/x.ini: cannot open configuration file");
}

TEST(IniReader, ListsAndWriterRoundTrip)
{
    amm::config::IniWriter w;
    w.set("s", "x", 0.1);
    w.set("s", "n", 3);
    w.set("s", "b", true);
    w.set("s", "l", "1, 2 3");
    auto ini = IniReader::fromText(w.str(), "w.ini");
    EXPECT_EQ(ini.getDouble("s", "x", 0), 0.1);
    EXPECT_EQ(ini.getInt("s", "n", 0), 3);
    EXPECT_TRUE(ini.getBool("s", "b", false));
    EXPECT_EQ(ini.getDoubleList("s", "l", {}), (std::vector<double>{1, 2, 3}));
}

TEST(IniReader, DuplicateSectionsAndKeysAreRefusedWithTheirLines)
{
    // MRPT's parser keeps the last of two without a word.
    EXPECT_EQ(errorOf([] { IniReader::fromText("[filter]\nparticles = 5\n\n[em]\nwindow = 3\n[filter]\nx = 1\n", "d.ini"); }),
              "d.ini: line 6: section [filter] appears twice (first at line 1)");
    EXPECT_EQ(errorOf([] { IniReader::fromText("[filter]\nparticles = 5\n# particles = 7\nparticles=9\n", "k.ini"); }),
              "k.ini: line 4: [filter] particles appears twice (first at line 2)");
    // The same key in two sections, and comments, are fine.
    EXPECT_NO_THROW(IniReader::fromText("[a]\nx = 1\n; x = 2\n[b]\nx = 2\n", "ok.ini"));
}

TEST(IniReader, ValuesSetOnTheCommandLineAreNamedAsSuch)
{
    auto ini = IniReader::fromText("[filter]\nparticles = 5\n", "t.ini");
    ini.applyOverride("filter.particles=abc");
    EXPECT_EQ(errorOf([&] { ini.getInt("filter", "particles", 1); }), "--set filter.particles=abc: expected an integer");
    ini.applyOverride("filter.particles=7");
    EXPECT_EQ(ini.getInt("filter", "particles", 1), 7);
    ini.applyOverride("filter.particels=10");
    EXPECT_EQ(errorOf([&] { ini.checkUnknown(); }), "--set filter.particels=10: unknown key in section [filter]");
    // A value from the file is still named by file, section and key.
    auto file = IniReader::fromText("[filter]\nparticles = x\n", "f.ini");
    EXPECT_EQ(errorOf([&] { file.getInt("filter", "particles", 1); }), "f.ini: [filter] particles = x: expected an integer");
}

TEST(IniReader, MrptsOwnLoadersMarkWhatTheyReadAndOverridesReachThem)
{
    auto ini = IniReader::fromText("[m]\nLF_stdHit = 0.2 // hit std\nlf_decimation = 5\ntypo = 1\n", "f.ini");
    ini.applyOverride("m.LF_stdHit=0.3");
    double std = 0;
    int dec = 0;
    const auto read = ini.readWithMrpt([&](const mrpt::config::CConfigFileBase& c) {
        std = c.read_double("m", "LF_stdHit", 0);
        dec = c.read_int("m", "LF_decimation", 0);  // as MRPT spells it: matched without regard to case
        (void)c.read_int("m", "absent", 7);
    });
    EXPECT_EQ(std, 0.3);
    EXPECT_EQ(dec, 5);
    ASSERT_EQ(read.size(), 2u);
    const std::pair<std::string, std::string> spelled{"m", "lf_decimation"};  // as spelled in the file
    EXPECT_NE(std::find(read.begin(), read.end(), spelled), read.end());
    EXPECT_EQ(errorOf([&] { ini.checkUnknown(); }), "f.ini: [m] typo = 1: unknown key in this section");
    EXPECT_EQ(ini.sections(), std::vector<std::string>{"m"});
}

TEST(IniReader, AnExceptionInsideMrptsLoaderIsAnInputError)
{
    auto ini = IniReader::fromText("[m]\nx = 1\n", "f.ini");
    const std::string e = errorOf([&] {
        ini.readWithMrpt([](const mrpt::config::CConfigFileBase& c) { c.read_string("m", "missing", "", true); });
    });
    EXPECT_EQ(e.rfind("f.ini: MRPT could not read its sections (", 0), 0u) << e;
}
