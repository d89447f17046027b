// Atomic outputs: every file of a run is written under a temporary name in the
// output folder and renamed into place only when the whole run succeeded, so a
// failed or interrupted run leaves the previous complete outputs (or nothing).
// Every member may be called from several threads at once (amm-experiment
// --jobs stages and commits its seeds' folders in parallel).
#pragma once

#include <mutex>
#include <string>
#include <vector>

namespace amm::io
{
class OutputDir
{
   public:
    /// Creates `dir` if needed; throws InputError if it cannot be created or written.
    explicit OutputDir(std::string dir);
    /// Removes the temporary files of an uncommitted run.
    ~OutputDir();
    OutputDir(const OutputDir&) = delete;
    OutputDir& operator=(const OutputDir&) = delete;

    const std::string& dir() const { return dir_; }

    /// Temporary path to write output `name` to (e.g. "steps.csv", "plots/err.png");
    /// it becomes dir/name at commit().
    std::string stage(const std::string& name);
    /// Temporary path of an output staged earlier (for tools that read it
    /// before commit, e.g. a plotting script); throws std::logic_error if none.
    std::string stagedPath(const std::string& name) const;
    /// Removes a staged output (e.g. a scratch file) so it is not committed.
    void discard(const std::string& name);
    /// Writes `content` to the staged file `name`.
    void write(const std::string& name, const std::string& content);
    /// Renames every staged file into place, `summary.json` last.
    void commit();
    /// Renames the staged files under `folder` (e.g. "seed_3/") into place now,
    /// its summary.json last: a part of a long run that is complete (one seed
    /// of an experiment) is final at once, whatever happens to the rest.
    void commitFolder(const std::string& folder);

   private:
    std::string dir_;
    /// Renames the staged files for which `pick(final path)` holds, summary.json last.
    template <class Pick>
    void commitWhere(Pick pick);

    mutable std::mutex mutex_;  ///< guards staged_ and committed_
    std::vector<std::pair<std::string, std::string>> staged_;  // (tmp, final)
    bool committed_ = false;
};

}  // namespace amm::io
