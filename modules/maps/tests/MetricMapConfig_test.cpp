// [MetricMap] through MRPT's own loader, checked strictly: pf-localization's
// shipped INI reads unchanged; typos, junk numbers and values outside their
// domain are InputErrors naming file, section, key and value.
#include <gtest/gtest.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/TMetricMapInitializer.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/maps/MetricMapConfig.h"

using amm::InputError;
using amm::config::IniReader;
using amm::maps::MetricMapConfig;
namespace fs = std::filesystem;

namespace
{
const std::string kPfIni = std::string(AMM_MRPT_DATASETS) + "/../config_files/pf-localization/localization_demo.ini";

const char* kGrid = R"(
[MetricMap]
occupancyGrid_count=1
[MetricMap_occupancyGrid_00_creationOpts]
resolution=0.05
[MetricMap_occupancyGrid_00_likelihoodOpts]
likelihoodMethod=4
LF_decimation=20
LF_stdHit=0.20
)";

/// The message of the InputError that `f` throws ("" if none).
template <class F>
std::string errorOf(F&& f)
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

MetricMapConfig read(IniReader& ini)
{
    MetricMapConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    return c;
}

const mrpt::maps::COccupancyGridMap2D::TMapDefinition& gridOf(const MetricMapConfig& c)
{
    return dynamic_cast<const mrpt::maps::COccupancyGridMap2D::TMapDefinition&>(**c.maps->begin());
}
}  // namespace

TEST(MetricMapConfig, PfLocalizationsShippedIniReadsUnchanged)
{
    if (!fs::exists(kPfIni)) GTEST_SKIP() << "mrpt-common config files not installed";
    IniReader ini(kPfIni);
    MetricMapConfig c;
    c.fromIni(ini);
    // pf-localization's own sections are not ours; everything MetricMap* is claimed.
    for (const char* s : {"KLD_options", "PF_options", "DummyOdometryParams", "LocalizationExperiment"})
        ini.claimSectionPrefix(s);
    EXPECT_NO_THROW(ini.checkUnknown());
    ASSERT_EQ(c.maps->size(), 1u);
    const auto& g = gridOf(c);
    EXPECT_FLOAT_EQ(g.resolution, 0.06f);
    EXPECT_EQ(g.likelihoodOpts.likelihoodMethod, mrpt::maps::COccupancyGridMap2D::lmLikelihoodField_Thrun);
    EXPECT_EQ(g.likelihoodOpts.LF_decimation, 20u);
    EXPECT_FLOAT_EQ(g.likelihoodOpts.LF_stdHit, 0.20f);
    EXPECT_NE(c.describe().find("lmLikelihoodField_Thrun, LF_decimation 20"), std::string::npos) << c.describe();
}

TEST(MetricMapConfig, EveryLikelihoodMethodByNumberOrName)
{
    for (const auto& [text, m] : std::vector<std::pair<std::string, int>>{{"0", 0},
                                                                          {"1", 1},
                                                                          {"lmRayTracing", 1},
                                                                          {"lmLikelihoodField_II", 5},
                                                                          {"lmMeanInformation", 0},
                                                                          {"lmCellsDifference", 3},
                                                                          {"4", 4}})
    {
        IniReader ini = IniReader::fromText(std::string(kGrid) + "[metric_map]\n", "t.ini");
        ini.applyOverride("MetricMap_occupancyGrid_00_likelihoodOpts.likelihoodMethod=" + text);
        const auto c = read(ini);
        EXPECT_EQ(static_cast<int>(gridOf(c).likelihoodOpts.likelihoodMethod), m) << text;
    }
}

TEST(MetricMapConfig, KeysMatchWithoutRegardToCaseAsInMrpt)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "lf_STDHIT = 0.3\n", "t.ini");
    const auto c = read(ini);
    EXPECT_FLOAT_EQ(gridOf(c).likelihoodOpts.LF_stdHit, 0.3f);
}

TEST(MetricMapConfig, TypoInAnMrptKeyIsAnUnknownKey)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "LF_decimaton = 10\n", "t.ini");
    MetricMapConfig c;
    c.fromIni(ini);
    const std::string e = errorOf([&] { ini.checkUnknown(); });
    EXPECT_NE(e.find("t.ini: [MetricMap_occupancyGrid_00_likelihoodOpts] LF_decimaton = 10: unknown key"),
              std::string::npos)
        << e;
}

TEST(MetricMapConfig, JunkAfterANumberIsRefused)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "LF_maxRange = 80m\n", "t.ini");
    const std::string e = errorOf([&] { read(ini); });
    EXPECT_NE(e.find("t.ini: [MetricMap_occupancyGrid_00_likelihoodOpts] LF_maxRange = 80m: expected a number"),
              std::string::npos)
        << e;
}

TEST(MetricMapConfig, ValuesOutsideTheirDomainAreRefused)
{
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"MetricMap_occupancyGrid_00_likelihoodOpts.LF_stdHit=abc", "LF_stdHit = abc: must be > 0"},
        {"MetricMap_occupancyGrid_00_likelihoodOpts.LF_decimation=0", "LF_decimation = 0: must be >= 1"},
        {"MetricMap_occupancyGrid_00_likelihoodOpts.LF_zHit=1.5", "LF_zHit = 1.5: must be in [0, 1]"},
        {"MetricMap_occupancyGrid_00_likelihoodOpts.likelihoodMethod=9", "likelihoodMethod = 9: must be one of"},
        {"MetricMap_occupancyGrid_00_likelihoodOpts.likelihoodMethod=lmConsensus",
         "likelihoodMethod = lmConsensus: the consensus methods are broken in MRPT 2.5.8"},
        {"MetricMap_occupancyGrid_00_likelihoodOpts.likelihoodMethod=6", "likelihoodMethod = 6: the consensus methods"},
        {"MetricMap_occupancyGrid_00_creationOpts.resolution=-1", "resolution = -1: must be > 0"},
        {"MetricMap.occupancyGrid_count=x", "[MetricMap] occupancyGrid_count = x: expected an integer"},
        {"MetricMap.occupancyGrid_count=0", "[MetricMap]: creates no map"},
    };
    for (const auto& [set, want] : cases)
    {
        IniReader ini = IniReader::fromText(kGrid, "t.ini");
        ini.applyOverride(set);
        const std::string e = errorOf([&] { read(ini); });
        // A value from --set is named as such ("--set S.K=V: why"); a section-wide
        // problem by the file.
        const size_t eq = want.find(" = ");
        const std::string full =
            eq == std::string::npos ? "t.ini: " + want : "--set " + set + want.substr(want.find(": ", eq));
        EXPECT_EQ(e.rfind(full, 0), 0u) << set << " -> " << e;
    }
}

TEST(MetricMapConfig, SectionsOfMapsNotCreatedAreIgnoredWithAWarning)
{
    std::vector<std::string> warnings;
    amm::log::ScopedSink sink([&](amm::log::Level l, const std::string& m) {
        if (l == amm::log::Level::Warning) warnings.push_back(m);
    });
    // MRPT 1.x keys in [MetricMap] that 2.5.8 ignores are tolerated too.
    std::string text = std::string(kGrid) + "[MetricMap_pointsMap_00_insertOpts]\nminDistBetweenLaserPoints=0.1\n";
    text.insert(text.find("occupancyGrid_count=1\n"), "likelihoodMapSelection=-1\nenableInsertion_gridMaps=1\n");
    IniReader ini = IniReader::fromText(text, "t.ini");
    EXPECT_NO_THROW(read(ini));
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("[MetricMap_pointsMap_00_insertOpts] ignored"), std::string::npos) << warnings[0];
}

TEST(MetricMapConfig, AnUnknownMetricMapSectionIsRefused)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "[MetricMap_occupancyGrid_00_likelihoodOptions]\nLF_stdHit=1\n", "t.ini");
    const std::string e = errorOf([&] { read(ini); });
    EXPECT_NE(e.find("[MetricMap_occupancyGrid_00_likelihoodOptions]: unknown section"), std::string::npos) << e;
}

TEST(MetricMapConfig, OurSectionWithoutMrptsIsRefused)
{
    IniReader ini = IniReader::fromText("[metric_map]\nsensor_labels = LASER\n", "t.ini");
    const std::string e = errorOf([&] { read(ini); });
    EXPECT_NE(e.find("t.ini: [MetricMap]: missing"), std::string::npos) << e;
}

TEST(MetricMapConfig, LabelsSelectTheScoredObservations)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "[metric_map]\nsensor_labels = LASER, FRONT\nignore_labels = REAR\n", "t.ini");
    const auto c = read(ini);
    EXPECT_TRUE(c.scores("LASER"));
    EXPECT_TRUE(c.scores("FRONT"));
    EXPECT_FALSE(c.scores("REAR"));
    EXPECT_TRUE(c.ignores("REAR"));
    EXPECT_FALSE(c.scores("OTHER"));
    EXPECT_FALSE(c.ignores("OTHER"));
    MetricMapConfig all;
    EXPECT_TRUE(all.scores("anything"));

    IniReader both = IniReader::fromText(std::string(kGrid) + "[metric_map]\nsensor_labels = LASER\nignore_labels = LASER\n", "t.ini");
    EXPECT_NE(errorOf([&] { read(both); }).find("[metric_map] ignore_labels = LASER: is also in sensor_labels"),
              std::string::npos);
}

TEST(MetricMapConfig, EffectiveConfigurationLoadsAgainWithTheSameMaps)
{
    IniReader ini = IniReader::fromText(std::string(kGrid) + "[metric_map]\nsensor_labels = LASER\nimage_resolution_m = 0.1\n", "t.ini");
    const auto c = read(ini);
    amm::config::IniWriter w;
    c.toIni(w);
    IniReader again = IniReader::fromText(w.str(), "again.ini");
    const auto d = read(again);
    EXPECT_EQ(d.describe(), c.describe());
    EXPECT_EQ(d.sensor_labels, c.sensor_labels);
    EXPECT_EQ(d.image_resolution_m, 0.1);
    EXPECT_EQ(d.mrpt_keys.size(), c.mrpt_keys.size());
    EXPECT_FLOAT_EQ(gridOf(d).likelihoodOpts.LF_stdHit, 0.2f);
}

TEST(MetricMapConfig, RejectedFileLeavesTheStructAsItWas)
{
    MetricMapConfig c;
    c.sensor_labels = {"KEEP"};
    IniReader ini = IniReader::fromText("[metric_map]\nsensor_labels = NEW\nimage_resolution_m = -1\n", "t.ini");
    EXPECT_THROW(c.fromIni(ini), InputError);
    EXPECT_EQ(c.sensor_labels, std::vector<std::string>{"KEEP"});
    EXPECT_FALSE(c.maps);
}

TEST(MetricMapConfig, MapSectionsReadFromAPfLocalizationIniUnchanged)
{
    if (!fs::exists(kPfIni)) GTEST_SKIP() << "mrpt-common config files not installed";
    IniReader ini = IniReader::fromText("[metric_map]\nmrpt_config = " + kPfIni + "\n", "ours.ini");
    const auto c = read(ini);
    ASSERT_EQ(c.maps->size(), 1u);
    EXPECT_EQ(gridOf(c).likelihoodOpts.LF_decimation, 20u);
    // The effective configuration carries the sections inline.
    amm::config::IniWriter w;
    c.toIni(w);
    IniReader again = IniReader::fromText(w.str(), "again.ini");
    EXPECT_EQ(read(again).describe(), c.describe());

    // A typo in the pf-localization INI's map sections names that file.
    const fs::path bad = fs::temp_directory_path() / ("amm_pf_typo_" + std::to_string(::getpid()) + ".ini");
    std::stringstream pf;
    pf << std::ifstream(kPfIni).rdbuf();
    std::string pfText = pf.str();
    const std::string header = "[MetricMap_occupancyGrid_00_likelihoodOpts]";
    ASSERT_NE(pfText.find(header), std::string::npos);
    pfText.insert(pfText.find(header) + header.size(), "\nLF_stdHitt=0.1");
    std::ofstream(bad) << pfText;
    IniReader withTypo = IniReader::fromText("[metric_map]\nmrpt_config = " + bad.string() + "\n", "ours.ini");
    const std::string e = errorOf([&] { read(withTypo); });
    EXPECT_NE(e.find(bad.string() + ": [MetricMap_occupancyGrid_00_likelihoodOpts] LF_stdHitt = 0.1: unknown key"),
              std::string::npos)
        << e;
    IniReader both = IniReader::fromText(std::string(kGrid) + "[metric_map]\nmrpt_config = " + kPfIni + "\n", "ours.ini");
    EXPECT_NE(errorOf([&] { read(both); }).find("ours.ini: [metric_map] mrpt_config = "), std::string::npos);
}
