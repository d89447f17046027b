// The maps a sensor model scores MRPT observations on (docs/laser.md):
// MRPT's own [MetricMap] sections — the part of a pf-localization INI that
// describes the maps, read by MRPT (TSetOfMetricMapInitializers) exactly as
// pf-localization reads them — and our [metric_map] section for the rest
// (which observations are scored, how an image becomes a grid).
//
// Strictness on MRPT's sections: every key in them must be one MRPT read
// (matched as MRPT matches, without regard to case), numbers must be numbers
// (MRPT's atof would read "20x" as 20 and "abc" as 0), and the grid, points,
// beacon and landmark options must lie in their domains. Sections of maps the
// [MetricMap] counts do not create are ignored with a warning (pf-localization
// ignores them too), as are the MRPT 1.x keys of [MetricMap] that MRPT 2.5
// no longer reads (likelihoodMapSelection, enableInsertion_*).
#pragma once

#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace mrpt::maps
{
class TSetOfMetricMapInitializers;
}
namespace amm::config
{
class IniReader;
class IniWriter;
}  // namespace amm::config

namespace amm::maps
{
/// One key of MRPT's map sections as written (comments stripped).
struct MrptKey
{
    std::string section, key, value;
};

struct MetricMapConfig
{
    static constexpr const char* kSection = "metric_map";
    /// MRPT's root section; the others are MetricMap_<kind>_<NN>_{creation,insert,likelihood}Opts.
    static constexpr const char* kMrptSection = "MetricMap";

    /// A pf-localization INI to read MRPT's map sections from instead of this
    /// file (relative to this file's folder): its [MetricMap*] sections are
    /// read and checked as they would be here, its other sections left alone.
    /// Empty: the sections are in this file.
    std::string mrpt_config;
    /// Observations scored by the maps, by sensor label; empty: every
    /// observation the maps can score. A scorable observation whose label is
    /// in neither list is an error (it is almost always a misnamed sensor).
    std::vector<std::string> sensor_labels;
    /// Sensor labels deliberately left unscored (e.g. a second scanner).
    std::vector<std::string> ignore_labels;
    /// Image maps (.png, .jpg, .bmp, .pgm, …): the size of a pixel [m]; 0
    /// (the default) refuses images, so that a resolution is never guessed.
    double image_resolution_m = 0;
    /// The pixel at the map origin (0, 0): x from the left, y from the BOTTOM
    /// row [px], as COccupancyGridMap2D::loadFromBitmapFile; empty: the
    /// image's centre.
    std::vector<double> image_origin_px;

    /// The map definitions MRPT read from [MetricMap] (null until fromIni).
    std::shared_ptr<const mrpt::maps::TSetOfMetricMapInitializers> maps;
    /// MRPT's sections as written, for the effective configuration.
    std::vector<MrptKey> mrpt_keys;

    /// Reads [section] and MRPT's sections through MRPT's own loader, then
    /// validates. Throws InputError "FILE: [section] key = value: …".
    void fromIni(config::IniReader& ini, const std::string& section = kSection);
    /// Writes [section] and MRPT's sections as read, inline (mrpt_config
    /// empty; the result loads again).
    void toIni(config::IniWriter& out, const std::string& section = kSection) const;
    /// Checks this struct's own keys (MRPT's options are checked by fromIni,
    /// where their written values are known).
    void validate(const std::string& where = "MetricMapConfig", const std::string& section = kSection,
                  const config::IniReader* ini = nullptr) const;

    /// Whether observations labelled `label` are to be scored.
    bool scores(const std::string& label) const;
    /// Whether `label` is listed in ignore_labels.
    bool ignores(const std::string& label) const;
    /// "1 occupancy grid (likelihoodMethod lmLikelihoodField_Thrun, LF_decimation 20)", for logs.
    std::string describe() const;
};

}  // namespace amm::maps
