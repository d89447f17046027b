#include "amm/io/Rawlog.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>

#include "amm/config/InputError.h"

namespace amm::io
{
namespace
{
/// MRPT 2.5's deserialisers of these classes read a uint32 count and size a
/// std::deque from it before reading one element (fuzz/README.md): a corrupt
/// count makes MRPT allocate up to 64 GiB. An object in MRPT's archive
/// format is (0x80 | name length), the class name, a version byte, its data;
/// the count follows the version. Every element takes at least two bytes (a
/// header byte and one name byte), so a count above half the bytes left is
/// corrupt. Checked wherever the class header appears, so nested ones too.
void checkContainerCounts(const uint8_t* buf, size_t total, const std::string& path)
{
    for (const std::string cls : {"mrpt::obs::CActionCollection", "mrpt::obs::CSensoryFrame"})
    {
        const std::string header = std::string(1, static_cast<char>(0x80 | cls.size())) + cls;
        const uint8_t* end = buf + total;
        for (const uint8_t* p = buf; p < end;)
        {
            const auto* hit = static_cast<const uint8_t*>(memmem(p, static_cast<size_t>(end - p), header.data(), header.size()));
            if (!hit) break;
            const uint8_t* count_at = hit + header.size() + 1;  // after the version byte
            if (count_at + 4 <= end)
            {
                const uint32_t n = static_cast<uint32_t>(count_at[0]) | (static_cast<uint32_t>(count_at[1]) << 8) |
                                   (static_cast<uint32_t>(count_at[2]) << 16) | (static_cast<uint32_t>(count_at[3]) << 24);
                const size_t left = static_cast<size_t>(end - (count_at + 4));
                if (n > left / 2)
                    throw InputError(path + ": byte " + std::to_string(hit - buf) + ": " + cls + " claims " +
                                     std::to_string(n) + " elements but only " + std::to_string(left) +
                                     " bytes follow (corrupt count)");
            }
            p = hit + 1;
        }
    }
}

/// Caps the process's address space at its current size plus `budget` bytes
/// while alive (RLIMIT_AS), so that any count-sized allocation MRPT's
/// deserialisers make from a corrupt file fails at once with bad_alloc
/// instead of taking GBs for minutes. A no-op in sanitizer builds, whose
/// shadow memory needs the whole address space (the fuzzers bound memory
/// with their own limits there).
class AddressSpaceBudget
{
   public:
    explicit AddressSpaceBudget(uint64_t budget)
    {
#ifndef AMM_SANITIZE_BUILD
        if (getrlimit(RLIMIT_AS, &old_) != 0) return;
        uint64_t pages = 0;
        std::ifstream("/proc/self/statm") >> pages;  // total program size, pages
        if (pages == 0) return;
        const uint64_t cap = pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE)) + budget;
        if (old_.rlim_cur != RLIM_INFINITY && cap >= old_.rlim_cur) return;
        rlimit r = old_;
        r.rlim_cur = cap;
        active_ = setrlimit(RLIMIT_AS, &r) == 0;
#else
        (void)budget;
#endif
    }
    ~AddressSpaceBudget()
    {
        if (active_) setrlimit(RLIMIT_AS, &old_);
    }
    AddressSpaceBudget(const AddressSpaceBudget&) = delete;
    AddressSpaceBudget& operator=(const AddressSpaceBudget&) = delete;

   private:
    rlimit old_{};
    bool active_ = false;
};
}  // namespace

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
    checkContainerCounts(static_cast<const uint8_t*>(mem.getRawBufferData()), total, path);
    mem.Seek(0);
    // What the objects may take beyond their bytes: 256 MB plus 32 × the file.
    const AddressSpaceBudget budget((uint64_t{256} << 20) + 32 * total);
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
        catch (const std::bad_alloc&)
        {
            throw InputError(where + ": corrupt record (it asks for more memory than a rawlog of " +
                             std::to_string(total) + " bytes can hold)");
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
