#include "amm/config/IniReader.h"

#include <mrpt/config/CConfigFileMemory.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace amm::config
{
namespace
{
std::string trim(const std::string& s)
{
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return {};
    const auto e = s.find_last_not_of(" \t\r\n");
    return s.substr(b, e - b + 1);
}

/// MRPT's dialect allows trailing comments after a value ("0.5 // note", "0.5 ; note").
std::string stripComment(const std::string& s)
{
    std::string r = s;
    for (const char* marker : {"//", ";", "#"})
    {
        const auto p = r.find(marker);
        if (p != std::string::npos) r = r.substr(0, p);
    }
    return trim(r);
}
}  // namespace

bool parseDouble(const std::string& s, double& out)
{
    const std::string t = trim(s);
    if (t.empty()) return false;
    const char* first = t.data();
    if (*first == '+') ++first;
    const char* last = t.data() + t.size();
    auto [ptr, ec] = std::from_chars(first, last, out);
    return ec == std::errc() && ptr == last && std::isfinite(out);
}

bool parseInt(const std::string& s, long long& out)
{
    const std::string t = trim(s);
    if (t.empty()) return false;
    const char* first = t.data();
    if (*first == '+') ++first;
    const char* last = t.data() + t.size();
    auto [ptr, ec] = std::from_chars(first, last, out);
    return ec == std::errc() && ptr == last;
}

std::string formatDouble(double x)
{
    char buf[64];
    auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), x);
    return std::string(buf, ptr);
}

bool Bounds::contains(double x) const
{
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    if (hi_open ? !(x < hi) : !(x <= hi)) return false;
    return true;
}

std::string Bounds::describe() const
{
    const bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
    if (hasLo && !hasHi) return std::string("must be ") + (lo_open ? "> " : ">= ") + formatDouble(lo);
    if (!hasLo && hasHi) return std::string("must be ") + (hi_open ? "< " : "<= ") + formatDouble(hi);
    if (hasLo && hasHi)
        return std::string("must be in ") + (lo_open ? "(" : "[") + formatDouble(lo) + ", " +
               formatDouble(hi) + (hi_open ? ")" : "]");
    return "must be a finite number";
}

namespace
{
/// MRPT's parser (it expands @define, ${var}, $env{...}, $eval{...}) throws
/// std::runtime_error on malformed text; that is bad user input, not an
/// internal error (found by fuzz/fuzz_ini.cpp).
/// MRPT's parser keeps the last of two equal sections or keys without a word;
/// a repeated one is almost always a mistake (two edits of the same setting).
void checkDuplicates(const std::string& text, const std::string& name)
{
    std::map<std::string, int> sections;                   // section → first line
    std::map<std::pair<std::string, std::string>, int> keys;  // (section, key) → first line
    std::string section;
    std::istringstream in(text);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n)
    {
        const std::string t = trim(line);
        if (t.empty() || t[0] == '#' || t[0] == ';' || t[0] == '@' || t.rfind("//", 0) == 0) continue;
        if (t[0] == '[')
        {
            const auto close = t.find(']');
            if (close == std::string::npos) continue;  // MRPT's parser reports it
            section = trim(t.substr(1, close - 1));
            const auto [it, fresh] = sections.emplace(section, n);
            if (!fresh)
                throw InputError(name + ": line " + std::to_string(n) + ": section [" + section +
                                 "] appears twice (first at line " + std::to_string(it->second) + ")");
            continue;
        }
        const auto eq = t.find('=');
        if (eq == std::string::npos) continue;
        const std::string key = trim(t.substr(0, eq));
        const auto [it, fresh] = keys.emplace(std::make_pair(section, key), n);
        if (!fresh)
            throw InputError(name + ": line " + std::to_string(n) + ": [" + section + "] " + key +
                             " appears twice (first at line " + std::to_string(it->second) + ")");
    }
}

std::unique_ptr<mrpt::config::CConfigFileMemory> parseIni(const std::string& text, const std::string& name)
{
    // MRPT stops reading at a NUL byte and silently ignores the rest.
    if (const auto nul = text.find('\0'); nul != std::string::npos)
        throw InputError(name + ": byte " + std::to_string(nul) + ": NUL byte (expected a text file)");
    checkDuplicates(text, name);
    try
    {
        return std::make_unique<mrpt::config::CConfigFileMemory>(text);
    }
    catch (const std::exception& e)
    {
        throw InputError(name + ": malformed configuration file (" + e.what() + ")");
    }
}
}  // namespace

IniReader::IniReader(const std::string& path) : name_(path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError(path + ": cannot open configuration file");
    std::stringstream ss;
    ss << f.rdbuf();
    if (f.bad()) throw InputError(path + ": cannot read configuration file");
    cfg_ = parseIni(ss.str(), path);
}

IniReader IniReader::fromText(const std::string& text, const std::string& name)
{
    IniReader r;
    r.name_ = name;
    r.cfg_ = parseIni(text, name);
    return r;
}

IniReader::~IniReader() = default;
IniReader::IniReader(IniReader&&) noexcept = default;
IniReader& IniReader::operator=(IniReader&&) noexcept = default;

void IniReader::applyOverride(const std::string& assignment)
{
    const auto eq = assignment.find('=');
    const auto dot = assignment.substr(0, eq).rfind('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == eq)
        throw InputError("--set " + assignment + ": expected SECTION.KEY=VALUE");
    const std::string section = trim(assignment.substr(0, dot));
    const std::string key = trim(assignment.substr(dot + 1, eq - dot - 1));
    const std::string value = trim(assignment.substr(eq + 1));
    cfg_->write(section, key, value);
    overrides_[{section, key}] = section + "." + key + "=" + value;
}

std::string IniReader::origin(const std::string& section, const std::string& key, const std::string& value) const
{
    const auto it = overrides_.find({section, key});
    if (it != overrides_.end()) return "--set " + it->second;
    return name_ + ": [" + section + "] " + key + " = " + value;
}

bool IniReader::hasSection(const std::string& section) const { return cfg_->sectionExists(section); }

bool IniReader::has(const std::string& section, const std::string& key) const
{
    return cfg_->keyExists(section, key);
}

std::string IniReader::raw(const std::string& section, const std::string& key) const
{
    if (!has(section, key)) return {};
    return stripComment(cfg_->read_string(section, key, ""));
}

void IniReader::markUsed(const std::string& section, const std::string& key)
{
    used_.insert({section, key});
    claimed_.insert(section);
}

void IniReader::fail(const std::string& section, const std::string& key, const std::string& value,
                     const std::string& expectation) const
{
    throw InputError(origin(section, key, value) + ": " + expectation);
}

double IniReader::getDouble(const std::string& section, const std::string& key, double def,
                            const Bounds& bounds)
{
    markUsed(section, key);
    if (!has(section, key)) return def;
    return requireDouble(section, key, bounds);
}

double IniReader::requireDouble(const std::string& section, const std::string& key,
                                const Bounds& bounds)
{
    markUsed(section, key);
    if (!has(section, key))
        throw InputError(name_ + ": [" + section + "] " + key + ": missing (a number " +
                         bounds.describe().substr(5) + " is required)");
    const std::string s = raw(section, key);
    double x = 0;
    if (!parseDouble(s, x)) fail(section, key, s, "expected a finite number");
    if (!bounds.contains(x)) fail(section, key, s, bounds.describe());
    return x;
}

long long IniReader::getInt(const std::string& section, const std::string& key, long long def,
                            long long lo, long long hi)
{
    markUsed(section, key);
    if (!has(section, key)) return def;
    const std::string s = raw(section, key);
    long long x = 0;
    if (!parseInt(s, x)) fail(section, key, s, "expected an integer");
    if (x < lo || x > hi) fail(section, key, s, intBoundsText(lo, hi));
    return x;
}

std::string intBoundsText(long long lo, long long hi)
{
    std::string e = "must be";
    if (lo != std::numeric_limits<long long>::min()) e += " >= " + std::to_string(lo);
    if (hi != std::numeric_limits<long long>::max())
        e += std::string(lo != std::numeric_limits<long long>::min() ? " and" : "") + " <= " + std::to_string(hi);
    return e;
}

void FieldCheck::range(const std::string& key, double v, const Bounds& b) const
{
    if (!std::isfinite(v)) fail(key, formatDouble(v), "expected a finite number");
    if (!b.contains(v)) fail(key, formatDouble(v), b.describe());
}

void FieldCheck::range(const std::string& key, long long v, long long lo, long long hi) const
{
    if (v < lo || v > hi) fail(key, std::to_string(v), intBoundsText(lo, hi));
}

void FieldCheck::fail(const std::string& key, const std::string& value, const std::string& expectation) const
{
    const std::string written = ini_ ? ini_->raw(section_, key) : std::string();
    if (ini_ && !written.empty()) throw InputError(ini_->origin(section_, key, written) + ": " + expectation);
    throw InputError(where_ + ": [" + section_ + "] " + key + " = " + (written.empty() ? value : written) + ": " +
                     expectation);
}

bool IniReader::getBool(const std::string& section, const std::string& key, bool def)
{
    markUsed(section, key);
    if (!has(section, key)) return def;
    std::string s = raw(section, key);
    std::transform(s.begin(), s.end(), s.begin(), ::tolower);
    if (s == "true" || s == "1" || s == "yes" || s == "on") return true;
    if (s == "false" || s == "0" || s == "no" || s == "off") return false;
    fail(section, key, s, "expected true or false");
}

std::string IniReader::getString(const std::string& section, const std::string& key,
                                 const std::string& def)
{
    markUsed(section, key);
    if (!has(section, key)) return def;
    return raw(section, key);
}

std::vector<double> IniReader::getDoubleList(const std::string& section, const std::string& key,
                                             const std::vector<double>& def)
{
    markUsed(section, key);
    if (!has(section, key)) return def;
    std::string s = raw(section, key);
    for (char& c : s)
        if (c == ',' || c == '[' || c == ']') c = ' ';
    std::istringstream is(s);
    std::vector<double> out;
    std::string tok;
    while (is >> tok)
    {
        double x = 0;
        if (!parseDouble(tok, x)) fail(section, key, raw(section, key), "expected a list of finite numbers");
        out.push_back(x);
    }
    return out;
}

namespace
{
std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/// MRPT's view of a configuration that records every key read through it.
class RecordingConfig : public mrpt::config::CConfigFileBase
{
   public:
    explicit RecordingConfig(const mrpt::config::CConfigFileBase& base) : base_(base) {}
    void getAllSections(std::vector<std::string>& sections) const override { base_.getAllSections(sections); }
    void getAllKeys(const std::string& section, std::vector<std::string>& keys) const override
    {
        base_.getAllKeys(section, keys);
    }
    void clear() override {}
    std::set<std::pair<std::string, std::string>> reads;  ///< lower-case (section, key)

   protected:
    void writeString(const std::string&, const std::string&, const std::string&) override {}
    std::string readString(const std::string& section, const std::string& name, const std::string& def,
                           bool failIfNotFound) const override
    {
        const_cast<RecordingConfig*>(this)->reads.insert({lower(section), lower(name)});
        // Untrimmed values are what MRPT's own CConfigFile returns; read_string trims them.
        return base_.read_string(section, name, def, failIfNotFound);
    }

   private:
    const mrpt::config::CConfigFileBase& base_;
};
}  // namespace

std::vector<std::pair<std::string, std::string>> IniReader::readWithMrpt(
    const std::function<void(const mrpt::config::CConfigFileBase&)>& read)
{
    RecordingConfig view(*cfg_);
    try
    {
        read(view);
    }
    catch (const InputError&)
    {
        throw;
    }
    catch (const std::exception& e)
    {
        std::string what = e.what();
        // MRPT's messages carry a stack trace after the first line.
        if (const auto nl = what.find('\n'); nl != std::string::npos) what = what.substr(0, nl);
        throw InputError(name_ + ": MRPT could not read its sections (" + what + ")");
    }
    std::vector<std::pair<std::string, std::string>> found;
    std::vector<std::string> sections;
    cfg_->getAllSections(sections);
    for (const auto& s : sections)
        for (const auto& k : keys(s))
            if (view.reads.count({lower(s), lower(k)}))
            {
                markUsed(s, k);
                found.emplace_back(s, k);
            }
    return found;
}

std::vector<std::string> IniReader::keys(const std::string& section) const
{
    std::vector<std::string> k;
    cfg_->getAllKeys(section, k);
    return k;
}

std::vector<std::string> IniReader::sections() const
{
    std::vector<std::string> s;
    cfg_->getAllSections(s);
    return s;
}

void IniReader::checkUnknown() const
{
    std::vector<std::string> sections;
    cfg_->getAllSections(sections);
    for (const auto& s : sections)
    {
        if (s.empty()) continue;
        const bool prefixed = std::any_of(claimedPrefixes_.begin(), claimedPrefixes_.end(),
                                          [&](const std::string& p) { return s.rfind(p, 0) == 0; });
        if (prefixed) continue;
        if (!claimed_.count(s))
            throw InputError(name_ + ": [" + s + "]: unknown section");
        for (const auto& k : keys(s))
            if (!used_.count({s, k}))
                throw InputError(origin(s, k, raw(s, k)) + ": unknown key in " +
                                 (overrides_.count({s, k}) ? "section [" + s + "]" : std::string("this section")));
    }
}

void IniWriter::set(const std::string& section, const std::string& key, const std::string& value)
{
    if (!sections_.count(section)) order_.push_back(section);
    auto& kv = sections_[section];
    for (auto& p : kv)
        if (p.first == key)
        {
            p.second = value;
            return;
        }
    kv.emplace_back(key, value);
}
void IniWriter::set(const std::string& section, const std::string& key, double value)
{
    set(section, key, formatDouble(value));
}
void IniWriter::set(const std::string& section, const std::string& key, long long value)
{
    set(section, key, std::to_string(value));
}
void IniWriter::set(const std::string& section, const std::string& key, bool value)
{
    set(section, key, std::string(value ? "true" : "false"));
}

std::string IniWriter::str() const
{
    std::string out;
    for (const auto& s : order_)
    {
        out += "[" + s + "]\n";
        for (const auto& [k, v] : sections_.at(s)) out += k + " = " + v + "\n";
        out += "\n";
    }
    return out;
}

}  // namespace amm::config
