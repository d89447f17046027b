// Strict rawlog reading and atomic rawlog writing (MRPT's format, gz or plain).
//
// MRPT's own loaders stop silently at the first unknown class or truncated
// object; readRawlog() reads the whole file and reports exactly which record
// failed, at which byte offset of the (uncompressed) stream, and why.
#pragma once

#include <mrpt/serialization/CSerializable.h>

#include <memory>
#include <string>
#include <vector>

namespace mrpt::obs
{
class CActionCollection;
class CSensoryFrame;
}  // namespace mrpt::obs

namespace amm::io
{
/// Every top-level object of a rawlog, in file order (CActionCollection,
/// CSensoryFrame or CObservation objects). Throws InputError naming the file,
/// record index and byte offset for unreadable, unknown-class, truncated or
/// corrupt records, and for an empty file.
std::vector<mrpt::serialization::CSerializable::Ptr> readRawlog(const std::string& path);

/// Writes a rawlog (gz-compressed) to `path` (a staged temporary path from
/// OutputDir, or any path). Objects are written as given.
class RawlogWriter
{
   public:
    explicit RawlogWriter(const std::string& path);
    ~RawlogWriter();
    void write(const mrpt::serialization::CSerializable& obj);
    /// Flushes and closes; throws InputError on I/O failure.
    void close();

   private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::string path_;
};

}  // namespace amm::io
