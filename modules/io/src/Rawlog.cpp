#include "amm/io/Rawlog.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <filesystem>

#include "amm/config/InputError.h"

namespace amm::io
{
std::vector<mrpt::serialization::CSerializable::Ptr> readRawlog(const std::string& path)
{
    if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": rawlog file not found");
    mrpt::io::CFileGZInputStream in;
    if (!in.open(path)) throw InputError(path + ": cannot open rawlog file");
    // Whole (decompressed) stream into memory, so that a failure can be told
    // apart from the end of the file and located by byte offset.
    mrpt::io::CMemoryStream mem;
    std::vector<uint8_t> chunk(1 << 20);
    for (;;)
    {
        size_t n = 0;
        try
        {
            n = in.Read(chunk.data(), chunk.size());
        }
        catch (const std::exception& e)
        {
            throw InputError(path + ": corrupt compressed data after byte " + std::to_string(mem.getTotalBytesCount()) +
                             " (" + e.what() + ")");
        }
        // CFileGZInputStream::Read returns gzread()'s int: -1 (a corrupt gz
        // stream) arrives as SIZE_MAX (found by fuzz/fuzz_rawlog.cpp).
        if (n > chunk.size())
            throw InputError(path + ": corrupt compressed data after byte " + std::to_string(mem.getTotalBytesCount()));
        if (n == 0) break;
        mem.Write(chunk.data(), n);
    }
    const uint64_t total = mem.getTotalBytesCount();
    if (total == 0) throw InputError(path + ": empty rawlog (no objects)");
    mem.Seek(0);
    auto ar = mrpt::serialization::archiveFrom(mem);
    std::vector<mrpt::serialization::CSerializable::Ptr> objs;
    while (mem.getPosition() < total)
    {
        const uint64_t at = mem.getPosition();
        const std::string where = path + ": record " + std::to_string(objs.size()) + " at byte " + std::to_string(at);
        try
        {
            auto o = ar.ReadObject();
            if (!o) throw InputError(where + ": null object");
            objs.push_back(std::move(o));
        }
        catch (const InputError&)
        {
            throw;
        }
        catch (const mrpt::serialization::CExceptionEOF&)
        {
            throw InputError(where + ": truncated record (file ends inside it)");
        }
        catch (const std::exception& e)
        {
            // MRPT nests exceptions: collect their "Message:" lines, innermost last.
            std::vector<std::string> messages;
            const std::string msg = e.what();
            for (size_t pos = msg.find("Message:"); pos != std::string::npos; pos = msg.find("Message:", pos + 1))
            {
                const auto nl = msg.find('\n', pos);
                const auto b = msg.find_first_not_of(' ', pos + 8);
                messages.push_back(msg.substr(b, nl == std::string::npos ? std::string::npos : nl - b));
            }
            if (messages.empty()) messages.push_back(msg.substr(0, msg.find('\n')));
            for (const auto& m : messages)
                if (m.find("not registered") != std::string::npos)
                    throw InputError(where + ": object of a class unknown to this program (" + m +
                                     "; load the library that defines it)");
            const std::string& inner = messages.back();
            if (inner.find("EOF") != std::string::npos)
                throw InputError(where + ": truncated record (file ends inside it)");
            throw InputError(where + ": corrupt record (" + inner + ")");
        }
    }
    return objs;
}

struct RawlogWriter::Impl
{
    mrpt::io::CFileGZOutputStream out;
};

RawlogWriter::RawlogWriter(const std::string& path) : impl_(std::make_unique<Impl>()), path_(path)
{
    if (!impl_->out.open(path)) throw InputError(path + ": cannot create rawlog file");
}

RawlogWriter::~RawlogWriter() = default;

void RawlogWriter::write(const mrpt::serialization::CSerializable& obj)
{
    auto ar = mrpt::serialization::archiveFrom(impl_->out);
    ar << obj;
}

void RawlogWriter::close()
{
    impl_->out.close();
}

}  // namespace amm::io
