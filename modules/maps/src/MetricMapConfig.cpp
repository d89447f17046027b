#include "amm/maps/MetricMapConfig.h"

#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/maps/CLandmarksMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/maps/TMetricMapInitializer.h>
#include <mrpt/maps/TMetricMapTypesRegistry.h>
#include <mrpt/typemeta/TEnumType.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <cctype>
#include <map>
#include <regex>
#include <sstream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"

namespace fs = std::filesystem;

namespace amm::maps
{
namespace
{
using Grid = mrpt::maps::COccupancyGridMap2D;

std::vector<std::string> words(const std::string& s)
{
    std::string t = s;
    for (char& c : t)
        if (c == ',') c = ' ';
    std::istringstream is(t);
    std::vector<std::string> out;
    for (std::string w; is >> w;) out.push_back(w);
    return out;
}

std::string join(const std::vector<std::string>& v)
{
    std::string s;
    for (const auto& w : v) s += (s.empty() ? "" : " ") + w;
    return s;
}

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

bool startsWith(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

/// MRPT's sections: [MetricMap] and [MetricMap_…].
bool isMrptSection(const std::string& s)
{
    return s == MetricMapConfig::kMrptSection || startsWith(s, std::string(MetricMapConfig::kMrptSection) + "_");
}

/// Keys that MRPT 1.x read and MRPT 2.5 (and pf-localization on it) ignores;
/// MRPT's own shipped INIs still carry them ([MetricMap] likelihoodMapSelection
/// and enableInsertion_*, grid minLaserScanNoiseStd, landmark alphaRatio and
/// beaconMaxRange: none of them is in MRPT 2.5.8's sources), and the grid's
/// rayTracing_decimation, which MRPT 2.5.8 has but never reads (it stays 10).
bool isLegacyKey(const std::string& key)
{
    static const char* kLegacy[] = {"likelihoodmapselection",      "enableinsertion_pointsmap",
                                    "enableinsertion_landmarksmap", "enableinsertion_gridmaps",
                                    "enableinsertion_gasgridmaps",  "enableinsertion_beaconmap",
                                    "minlaserscannoisestd",         "alpharatio",
                                    "beaconmaxrange",               "raytracing_decimation"};
    const std::string k = lower(key);
    return std::any_of(std::begin(kLegacy), std::end(kLegacy), [&](const char* l) { return k == l; });
}

/// MRPT parses numbers with atof: "20x" is 20 and "0.2.5" is 0.2. A value that
/// starts like a number must be one (or a list of them); names (enum values
/// such as lmLikelihoodField_Thrun, true/false) are MRPT's to judge.
void checkNumberSyntax(config::IniReader& ini, const std::string& s, const std::string& k)
{
    const std::string v = ini.raw(s, k);
    if (v.empty() || !(std::isdigit(static_cast<unsigned char>(v[0])) || v[0] == '-' || v[0] == '+' || v[0] == '.'))
        return;
    std::string t = v;
    for (char& c : t)
        if (c == ',' || c == '[' || c == ']') c = ' ';
    std::istringstream is(t);
    for (std::string w; is >> w;)
    {
        double x = 0;
        if (!config::parseDouble(w, x)) ini.fail(s, k, v, "expected a number (MRPT would read only its leading digits)");
    }
}

/// Counts of [MetricMap] (<kind>_count), strictly: a non-negative integer.
std::map<std::string, long long> mapCounts(config::IniReader& ini)
{
    std::map<std::string, long long> n;
    for (const auto& [name, info] : mrpt::maps::internal::TMetricMapTypesRegistry::Instance().getAllRegistered())
    {
        (void)info;
        const std::string key = name + "_count";
        if (ini.has(MetricMapConfig::kMrptSection, key))
            n[name] = ini.getInt(MetricMapConfig::kMrptSection, key, 0, 0, 99);
    }
    return n;
}

/// The section prefix of each initializer MRPT made, in MRPT's order
/// (TSetOfMetricMapInitializers::loadFromConfigFile walks the registry).
std::vector<std::string> sectionPrefixes(const std::map<std::string, long long>& counts)
{
    std::vector<std::string> out;
    for (const auto& [name, info] : mrpt::maps::internal::TMetricMapTypesRegistry::Instance().getAllRegistered())
    {
        (void)info;
        const auto it = counts.find(name);
        for (long long i = 0; it != counts.end() && i < it->second; ++i)
        {
            char buf[24];
            std::snprintf(buf, sizeof(buf), "_%02lld", i);
            out.push_back(std::string(MetricMapConfig::kMrptSection) + "_" + name + buf);
        }
    }
    return out;
}

void checkGrid(const config::IniReader& ini, const std::string& prefix, const Grid::TMapDefinition& d)
{
    using config::Bounds;
    const config::FieldCheck create(ini.name(), prefix + "_creationOpts", &ini);
    create.range("resolution", static_cast<double>(d.resolution), Bounds::gt(0));
    create.that(d.min_x < d.max_x, "max_x", config::formatDouble(d.max_x), "must be > min_x");
    create.that(d.min_y < d.max_y, "max_y", config::formatDouble(d.max_y), "must be > min_y");
    const auto& L = d.likelihoodOpts;
    const config::FieldCheck lik(ini.name(), prefix + "_likelihoodOpts", &ini);
    // MRPT's loader stores any integer into the enum; reading an out-of-range
    // value through the enum type is undefined, so read its bytes.
    static_assert(sizeof(L.likelihoodMethod) == sizeof(int));
    int m = 0;
    std::memcpy(&m, &L.likelihoodMethod, sizeof m);
    lik.that(m >= Grid::lmMeanInformation && m <= Grid::lmConsensusOWA, "likelihoodMethod", std::to_string(m),
             "must be one of 0 … 6 or lmMeanInformation, lmRayTracing, lmConsensus, lmCellsDifference, "
             "lmLikelihoodField_Thrun, lmLikelihoodField_II, lmConsensusOWA");
    // MRPT 2.5.8's consensus methods are broken: lmConsensus reads cells
    // outside the grid for scan points outside it (a segfault in our tests),
    // lmConsensusOWA returns a constant for every laser scan and throws for
    // anything else.
    lik.that(m != Grid::lmConsensus && m != Grid::lmConsensusOWA, "likelihoodMethod", ini.raw(prefix + "_likelihoodOpts", "likelihoodMethod"),
             "the consensus methods are broken in MRPT 2.5.8 (lmConsensus reads outside the grid, lmConsensusOWA "
             "ignores laser scans): use lmLikelihoodField_Thrun, lmLikelihoodField_II, lmRayTracing, "
             "lmMeanInformation or lmCellsDifference");
    lik.range("LF_stdHit", static_cast<double>(L.LF_stdHit), Bounds::gt(0));
    lik.range("LF_zHit", static_cast<double>(L.LF_zHit), Bounds::closed(0, 1));
    lik.range("LF_zRandom", static_cast<double>(L.LF_zRandom), Bounds::closed(0, 1));
    lik.range("LF_maxRange", static_cast<double>(L.LF_maxRange), Bounds::gt(0));
    lik.range("LF_maxCorrsDistance", static_cast<double>(L.LF_maxCorrsDistance), Bounds::gt(0));
    lik.range("LF_decimation", static_cast<long long>(L.LF_decimation), 1, 1000000);
    lik.range("MI_skip_rays", static_cast<long long>(L.MI_skip_rays), 1, 1000000);
    lik.range("MI_exponent", static_cast<double>(L.MI_exponent), Bounds::gt(0));
    lik.range("MI_ratio_max_distance", static_cast<double>(L.MI_ratio_max_distance), Bounds::gt(0));
    lik.range("rayTracing_decimation", static_cast<long long>(L.rayTracing_decimation), 1, 1000000);
    lik.range("rayTracing_stdHit", static_cast<double>(L.rayTracing_stdHit), Bounds::gt(0));
    lik.range("consensus_takeEachRange", static_cast<long long>(L.consensus_takeEachRange), 1, 1000000);
    lik.range("consensus_pow", static_cast<double>(L.consensus_pow), Bounds::gt(0));
    const config::FieldCheck ins(ini.name(), prefix + "_insertOpts", &ini);
    ins.range("maxDistanceInsertion", static_cast<double>(d.insertionOpts.maxDistanceInsertion), Bounds::gt(0));
    ins.range("maxOccupancyUpdateCertainty", static_cast<double>(d.insertionOpts.maxOccupancyUpdateCertainty),
              Bounds::closed(0, 1));
}

/// The domains of the options of the map kinds whose likelihood we use.
void checkMapOptions(const config::IniReader& ini, const std::string& prefix, const mrpt::maps::TMetricMapInitializer& mi)
{
    using config::Bounds;
    const config::FieldCheck lik(ini.name(), prefix + "_likelihoodOpts", &ini);
    if (const auto* g = dynamic_cast<const Grid::TMapDefinition*>(&mi))
        checkGrid(ini, prefix, *g);
    else if (const auto* p = dynamic_cast<const mrpt::maps::CSimplePointsMap::TMapDefinition*>(&mi))
    {
        lik.range("sigma_dist", p->likelihoodOpts.sigma_dist, Bounds::gt(0));
        lik.range("max_corr_distance", p->likelihoodOpts.max_corr_distance, Bounds::gt(0));
        lik.range("decimation", static_cast<long long>(p->likelihoodOpts.decimation), 1, 1000000);
    }
    else if (const auto* b = dynamic_cast<const mrpt::maps::CBeaconMap::TMapDefinition*>(&mi))
        lik.range("rangeStd", b->likelihoodOpts.rangeStd, Bounds::gt(0));
    else if (const auto* l = dynamic_cast<const mrpt::maps::CLandmarksMap::TMapDefinition*>(&mi))
    {
        lik.range("beaconRangesStd", static_cast<double>(l->likelihoodOpts.beaconRangesStd), Bounds::gt(0));
        lik.range("rangeScan2D_decimation", static_cast<long long>(l->likelihoodOpts.rangeScan2D_decimation), 1,
                  1000000);
    }
}

/// MRPT's map sections that MRPT did not read: those of maps the counts do
/// not create are ignored with a warning (as pf-localization ignores them);
/// those of created maps are claimed, so their unread keys are reported.
void claimMapSections(config::IniReader& ini, const std::map<std::string, long long>& counts,
                      const std::vector<std::pair<std::string, std::string>>& read)
{
    static const std::regex kMapSection("MetricMap_([A-Za-z0-9]+)_([0-9]{2})_(creationOpts|insertOpts|likelihoodOpts)");
    for (const auto& s : ini.sections())
    {
        std::smatch m;
        if (!std::regex_match(s, m, kMapSection)) continue;
        const bool wasRead = std::any_of(read.begin(), read.end(), [&](const auto& r) { return r.first == s; });
        if (wasRead) continue;
        long long n = 0;
        for (const auto& [name, c] : counts)
            if (lower(name) == lower(m[1].str())) n = c;
        if (std::stoll(m[2].str()) < n)
            ini.claimSection(s);
        else
        {
            log::warn(ini.name() + ": [" + s + "] ignored: [" + MetricMapConfig::kMrptSection + "] " + m[1].str() +
                      "_count = " + std::to_string(n) + " creates no such map");
            ini.claimSectionPrefix(s);
        }
    }
}
}  // namespace

namespace
{
/// MRPT's map sections of `src`, read by MRPT's own loader and checked.
std::shared_ptr<mrpt::maps::TSetOfMetricMapInitializers> readMrptSections(config::IniReader& src,
                                                                          std::vector<MrptKey>& keys)
{
    const char* root = MetricMapConfig::kMrptSection;
    if (!src.hasSection(root))
        throw InputError(src.name() + ": [" + root + "]: missing (the maps to score observations on: the " +
                         "[MetricMap] sections of your pf-localization INI, e.g. occupancyGrid_count = 1)");
    const auto counts = mapCounts(src);
    auto set = std::make_shared<mrpt::maps::TSetOfMetricMapInitializers>();
    const auto read =
        src.readWithMrpt([&](const mrpt::config::CConfigFileBase& c) { set->loadFromConfigFile(c, root); });
    if (set->size() == 0)
        throw InputError(src.name() + ": [" + root + "]: creates no map (expected e.g. occupancyGrid_count = 1)");
    for (const auto& [s, k] : read) checkNumberSyntax(src, s, k);
    const auto prefixes = sectionPrefixes(counts);
    size_t i = 0;
    for (const auto& mi : *set) checkMapOptions(src, i < prefixes.size() ? prefixes[i++] : root, *mi);
    claimMapSections(src, counts, read);
    for (const auto& s : src.sections())
        if (isMrptSection(s))
            for (const auto& k : src.keys(s))
                if (isLegacyKey(k))
                {
                    const std::string v = src.getString(s, k, "");
                    if (lower(k) == "raytracing_decimation" && v != "10")
                        log::warn(src.name() + ": [" + s + "] " + k + " = " + v +
                                  ": MRPT 2.5.8 does not read this key; the ray-tracing likelihood decimates by 10");
                }
    keys.clear();
    for (const auto& [s, k] : read) keys.push_back({s, k, src.raw(s, k)});
    return set;
}
}  // namespace

void MetricMapConfig::fromIni(config::IniReader& ini, const std::string& section)
{
    // Assigned key by key, then validated: a rejected file leaves *this as it was.
    const MetricMapConfig before = *this;
    try
    {
        ini.claimSection(section);
        mrpt_config = ini.getString(section, "mrpt_config", mrpt_config);
        sensor_labels = words(ini.getString(section, "sensor_labels", join(sensor_labels)));
        ignore_labels = words(ini.getString(section, "ignore_labels", join(ignore_labels)));
        image_resolution_m = ini.getDouble(section, "image_resolution_m", image_resolution_m);
        image_origin_px = ini.getDoubleList(section, "image_origin_px", image_origin_px);
        validate(ini.name(), section, &ini);
        if (mrpt_config.empty())
            maps = readMrptSections(ini, mrpt_keys);
        else
        {
            if (ini.hasSection(kMrptSection))
                ini.fail(section, "mrpt_config", mrpt_config,
                         "MRPT's map sections are either in this file ([MetricMap]) or in mrpt_config, not both");
            fs::path p = mrpt_config;
            if (p.is_relative()) p = fs::path(ini.name()).parent_path() / p;
            config::IniReader src(p.string());
            maps = readMrptSections(src, mrpt_keys);
            // The rest of a pf-localization INI is pf-localization's.
            for (const auto& s : src.sections())
                if (!isMrptSection(s)) src.claimSectionPrefix(s);
            src.checkUnknown();
        }
    }
    catch (...)
    {
        *this = before;
        throw;
    }
}

void MetricMapConfig::toIni(config::IniWriter& out, const std::string& section) const
{
    out.set(section, "mrpt_config", "");
    out.set(section, "sensor_labels", join(sensor_labels));
    out.set(section, "ignore_labels", join(ignore_labels));
    out.set(section, "image_resolution_m", image_resolution_m);
    std::string origin;
    for (double x : image_origin_px) origin += (origin.empty() ? "" : " ") + config::formatDouble(x);
    out.set(section, "image_origin_px", origin);
    for (const auto& k : mrpt_keys) out.set(k.section, k.key, k.value);
}

void MetricMapConfig::validate(const std::string& where, const std::string& section,
                               const config::IniReader* ini) const
{
    const config::FieldCheck check(where, section, ini);
    check.range("image_resolution_m", image_resolution_m, config::Bounds::ge(0));
    check.that(image_origin_px.empty() || image_origin_px.size() == 2, "image_origin_px",
               std::to_string(image_origin_px.size()) + " numbers", "expected two numbers X Y [px]");
    for (const auto& l : sensor_labels)
        check.that(!ignores(l), "ignore_labels", l, "is also in sensor_labels");
}

bool MetricMapConfig::ignores(const std::string& label) const
{
    return std::find(ignore_labels.begin(), ignore_labels.end(), label) != ignore_labels.end();
}

bool MetricMapConfig::scores(const std::string& label) const
{
    if (ignores(label)) return false;
    return sensor_labels.empty() || std::find(sensor_labels.begin(), sensor_labels.end(), label) != sensor_labels.end();
}

std::string MetricMapConfig::describe() const
{
    if (!maps) return "no maps";
    std::string s;
    for (const auto& mi : *maps)
    {
        std::string d = mi->getMetricMapClassType()->className;
        if (const auto* g = dynamic_cast<const Grid::TMapDefinition*>(mi.get()))
            d = "occupancy grid (likelihoodMethod " +
                mrpt::typemeta::TEnumType<Grid::TLikelihoodMethod>::value2name(g->likelihoodOpts.likelihoodMethod) +
                ", LF_decimation " + std::to_string(g->likelihoodOpts.LF_decimation) + ")";
        s += (s.empty() ? "" : ", ") + d;
    }
    return s;
}

}  // namespace amm::maps
