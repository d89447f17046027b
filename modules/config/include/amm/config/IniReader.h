// Strict INI reading on top of MRPT's CConfigFile.
//
// CConfigFile silently falls back to defaults on missing or malformed values;
// this class parses every number strictly (no trailing junk, no NaN/inf), checks
// bounds, and reports unknown sections and keys, with messages of the form
//   ini/thesis.ini: [motion] a_Vv = -0.5: must be > 0
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "amm/config/InputError.h"

namespace mrpt::config
{
class CConfigFileBase;
}

namespace amm::config
{
/// Allowed interval for a number read from an INI file.
struct Bounds
{
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;

    static Bounds any() { return {}; }
    static Bounds gt(double x) { return {x, std::numeric_limits<double>::infinity(), true, false}; }
    static Bounds ge(double x) { return {x, std::numeric_limits<double>::infinity(), false, false}; }
    static Bounds closed(double a, double b) { return {a, b, false, false}; }
    static Bounds openClosed(double a, double b) { return {a, b, true, false}; }
    static Bounds closedOpen(double a, double b) { return {a, b, false, true}; }

    bool contains(double x) const;
    /// Human-readable expectation: "must be > 0", "must be in (0, 1]".
    std::string describe() const;
};

class IniReader
{
   public:
    /// Loads `path`; throws InputError if it is missing or unreadable.
    explicit IniReader(const std::string& path);
    /// From text in memory; `name` is used in messages.
    static IniReader fromText(const std::string& text, const std::string& name);
    ~IniReader();
    IniReader(IniReader&&) noexcept;
    IniReader& operator=(IniReader&&) noexcept;

    const std::string& name() const { return name_; }

    /// Applies a command-line override "SECTION.KEY=VALUE".
    void applyOverride(const std::string& assignment);

    bool hasSection(const std::string& section) const;
    bool has(const std::string& section, const std::string& key) const;

    double getDouble(const std::string& section, const std::string& key, double def,
                     const Bounds& bounds = Bounds::any());
    double requireDouble(const std::string& section, const std::string& key,
                         const Bounds& bounds = Bounds::any());
    long long getInt(const std::string& section, const std::string& key, long long def,
                     long long lo = std::numeric_limits<long long>::min(),
                     long long hi = std::numeric_limits<long long>::max());
    /// An int key: bounded to int's range (or [lo, hi]) before it is narrowed,
    /// so a huge value is an InputError naming the key, never a wrapped number.
    int getInt32(const std::string& section, const std::string& key, int def,
                 int lo = std::numeric_limits<int>::min(), int hi = std::numeric_limits<int>::max())
    {
        return static_cast<int>(getInt(section, key, def, lo, hi));
    }
    bool getBool(const std::string& section, const std::string& key, bool def);
    std::string getString(const std::string& section, const std::string& key,
                          const std::string& def);
    /// A list of numbers separated by spaces or commas.
    std::vector<double> getDoubleList(const std::string& section, const std::string& key,
                                      const std::vector<double>& def);
    /// An enum written as a name; `choices` maps names to values.
    template <class E>
    E getEnum(const std::string& section, const std::string& key, E def,
              const std::vector<std::pair<std::string, E>>& choices)
    {
        if (!has(section, key))
        {
            markUsed(section, key);
            return def;
        }
        const std::string s = getString(section, key, "");
        std::string names;
        for (const auto& [n, v] : choices)
        {
            if (n == s) return v;
            names += (names.empty() ? "" : ", ") + n;
        }
        fail(section, key, s, "must be one of: " + names);
    }

    /// All keys of a section (in file order of MRPT's parser).
    std::vector<std::string> keys(const std::string& section) const;
    /// All sections of the file.
    std::vector<std::string> sections() const;

    /// Marks a section as known to the program (its keys are then checked).
    void claimSection(const std::string& section) { claimed_.insert(section); }
    /// Marks every section whose name starts with `prefix` as known, without
    /// key checks (e.g. MRPT map sections read by MRPT itself).
    void claimSectionPrefix(const std::string& prefix) { claimedPrefixes_.push_back(prefix); }
    /// Throws for a section nobody claimed or a key in a claimed section that was
    /// never read: almost always a typo.
    void checkUnknown() const;

    [[noreturn]] void fail(const std::string& section, const std::string& key,
                           const std::string& value, const std::string& expectation) const;

    /// Raw value (as written, trimmed); empty if absent.
    std::string raw(const std::string& section, const std::string& key) const;
    /// Where a value came from, for messages: "--set SECTION.KEY=VALUE" when
    /// the command line set it, else "FILE: [section] key = value".
    std::string origin(const std::string& section, const std::string& key, const std::string& value) const;

    /// Lets one of MRPT's own loaders read the file (e.g.
    /// TSetOfMetricMapInitializers::loadFromConfigFile): `read` gets it as
    /// MRPT's CConfigFileBase, with every override applied. Each key it reads
    /// is marked as used (matched without regard to case, as MRPT matches) and
    /// its section claimed, so checkUnknown() reports the keys MRPT never read.
    /// Returns the (section, key) pairs it read that exist in the file, as
    /// spelled there. An exception MRPT throws becomes an InputError naming the file.
    std::vector<std::pair<std::string, std::string>> readWithMrpt(
        const std::function<void(const mrpt::config::CConfigFileBase&)>& read);

   private:
    IniReader() = default;
    void markUsed(const std::string& section, const std::string& key);

    std::string name_;
    std::unique_ptr<mrpt::config::CConfigFileBase> cfg_;
    std::set<std::string> claimed_;
    std::vector<std::string> claimedPrefixes_;
    std::set<std::pair<std::string, std::string>> used_;
    std::map<std::pair<std::string, std::string>, std::string> overrides_;  ///< (section, key) → "section.key=value"
};

/// Range checks of a configuration struct's fields, for its validate():
/// messages "WHERE: [section] key = value: must be …", the same as IniReader's
/// own. With `ini`, the value is quoted as written in the file (when it is).
class FieldCheck
{
   public:
    FieldCheck(std::string where, std::string section, const IniReader* ini = nullptr)
        : where_(std::move(where)), section_(std::move(section)), ini_(ini)
    {
    }
    void range(const std::string& key, double v, const Bounds& b) const;
    void range(const std::string& key, long long v, long long lo, long long hi) const;
    /// Fails with `expectation` unless `ok`; `value` is the offending value as text.
    void that(bool ok, const std::string& key, const std::string& value, const std::string& expectation) const
    {
        if (!ok) fail(key, value, expectation);
    }
    [[noreturn]] void fail(const std::string& key, const std::string& value, const std::string& expectation) const;

   private:
    std::string where_, section_;
    const IniReader* ini_;
};

/// "must be >= lo and <= hi" (either side left out when unbounded).
std::string intBoundsText(long long lo, long long hi);

/// Parses a whole string as a finite double (std::from_chars, no junk).
bool parseDouble(const std::string& s, double& out);
bool parseInt(const std::string& s, long long& out);

/// Builds INI text section by section (the effective configuration of a run).
class IniWriter
{
   public:
    void set(const std::string& section, const std::string& key, const std::string& value);
    void set(const std::string& section, const std::string& key, double value);
    void set(const std::string& section, const std::string& key, long long value);
    void set(const std::string& section, const std::string& key, int value)
    {
        set(section, key, static_cast<long long>(value));
    }
    void set(const std::string& section, const std::string& key, size_t value)
    {
        set(section, key, static_cast<long long>(value));
    }
    void set(const std::string& section, const std::string& key, bool value);
    void set(const std::string& section, const std::string& key, const char* value)
    {
        set(section, key, std::string(value));
    }
    /// INI text, sections in first-use order.
    std::string str() const;

   private:
    std::vector<std::string> order_;
    std::map<std::string, std::vector<std::pair<std::string, std::string>>> sections_;
};

/// Shortest text that round-trips the double exactly.
std::string formatDouble(double x);

}  // namespace amm::config
