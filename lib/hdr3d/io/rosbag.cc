#include "hdr3d/io/rosbag.h"

#include <bzlib.h>
#include <lz4frame.h>

#include <cstring>
#include <map>
#include <memory>

#include "hdr3d/core/error.h"

namespace hdr3d::rosbag {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpIndex = 0x04, kOpChunk = 0x05,
                  kOpChunkInfo = 0x06, kOpConnection = 0x07;

uint32_t U32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);  // little-endian, as the format and every host hdr3d builds on
  return v;
}

// A record header's fields, name -> value (binary).
using Fields = std::map<std::string, std::string>;

Fields ParseFields(const char* p, size_t n, const std::string& source, uint64_t offset) {
  Fields fields;
  size_t i = 0;
  while (i < n) {
    if (n - i < 4)
      throw InputError(source,
                       "record at byte " + std::to_string(offset) + ": truncated header field");
    const uint32_t len = U32(p + i);
    i += 4;
    if (len > n - i)
      throw InputError(source, "record at byte " + std::to_string(offset) +
                                   ": header field longer than its header");
    const char* f = p + i;
    const void* eq = std::memchr(f, '=', len);
    if (eq == nullptr)
      throw InputError(source,
                       "record at byte " + std::to_string(offset) + ": header field without '='");
    const size_t name_len = static_cast<size_t>(static_cast<const char*>(eq) - f);
    fields[std::string(f, name_len)] = std::string(f + name_len + 1, len - name_len - 1);
    i += len;
  }
  return fields;
}

const std::string& Field(const Fields& fields, const char* name, const std::string& source,
                         uint64_t offset) {
  auto it = fields.find(name);
  if (it == fields.end()) {
    throw InputError(
        source, "record at byte " + std::to_string(offset) + ": no '" + name + "' header field");
  }
  return it->second;
}

uint32_t FieldU32(const Fields& fields, const char* name, const std::string& source,
                  uint64_t offset) {
  const std::string& v = Field(fields, name, source, offset);
  if (v.size() != 4) {
    throw InputError(source, "record at byte " + std::to_string(offset) + ": field '" + name +
                                 "' is not 4 bytes");
  }
  return U32(v.data());
}

// Reads records one after another from a byte source: a stream (the file) or a buffer (a
// decompressed chunk).
class RecordSource {
 public:
  virtual ~RecordSource() = default;
  // Reads exactly n bytes into out; false when the data ends first (Offset() then tells whether
  // any byte was consumed).
  virtual bool Read(size_t n, std::string* out) = 0;
  virtual uint64_t Offset() const = 0;
};

class StreamSource : public RecordSource {
 public:
  StreamSource(std::istream& in, uint64_t offset) : in_(in), offset_(offset) {}
  bool Read(size_t n, std::string* out) override {
    out->resize(n);
    in_.read(out->data(), static_cast<std::streamsize>(n));
    const size_t got = static_cast<size_t>(in_.gcount());
    offset_ += got;
    return got == n;
  }
  uint64_t Offset() const override { return offset_; }

 private:
  std::istream& in_;
  uint64_t offset_;
};

class BufferSource : public RecordSource {
 public:
  explicit BufferSource(const std::string& data) : data_(data) {}
  bool Read(size_t n, std::string* out) override {
    if (n > data_.size() - pos_) {
      pos_ = data_.size();
      return false;
    }
    out->assign(data_, pos_, n);
    pos_ += n;
    return true;
  }
  uint64_t Offset() const override { return pos_; }

 private:
  const std::string& data_;
  size_t pos_ = 0;
};

struct Record {
  uint64_t offset = 0;
  Fields header;
  uint8_t op = 0;
  std::string data;
};

// The next record, or false at the end. `truncated` is set when the data ends inside a record.
bool NextRecord(RecordSource& src, const std::string& source, uint64_t max_bytes, Record* r,
                bool* truncated) {
  r->offset = src.Offset();
  std::string len_bytes, header;
  *truncated = false;
  if (!src.Read(4, &len_bytes)) {
    *truncated = src.Offset() != r->offset;
    return false;
  }
  const uint32_t header_len = U32(len_bytes.data());
  if (header_len > max_bytes) {
    throw InputError(source, "record at byte " + std::to_string(r->offset) + ": header of " +
                                 std::to_string(header_len) + " bytes (not a bag, or damaged)");
  }
  if (!src.Read(header_len, &header) || !src.Read(4, &len_bytes)) {
    *truncated = true;
    return false;
  }
  r->header = ParseFields(header.data(), header.size(), source, r->offset);
  const std::string& op = Field(r->header, "op", source, r->offset);
  if (op.size() != 1)
    throw InputError(source,
                     "record at byte " + std::to_string(r->offset) + ": 'op' is not 1 byte");
  r->op = static_cast<uint8_t>(op[0]);
  const uint32_t data_len = U32(len_bytes.data());
  if (data_len > max_bytes) {
    throw InputError(source, "record at byte " + std::to_string(r->offset) + ": " +
                                 std::to_string(data_len) +
                                 " bytes of data, more than the reader's limit");
  }
  if (!src.Read(data_len, &r->data)) {
    *truncated = true;
    return false;
  }
  return true;
}

std::string Decompress(const std::string& compression, const std::string& data, uint32_t size,
                       const std::string& source, uint64_t offset) {
  const std::string where = "chunk at byte " + std::to_string(offset);
  std::string out(size, '\0');
  if (compression == "none") {
    if (data.size() != size) throw InputError(source, where + ": size does not match its data");
    return data;
  }
  if (compression == "bz2") {
    unsigned int out_len = size;
    const int rc = BZ2_bzBuffToBuffDecompress(out.data(), &out_len, const_cast<char*>(data.data()),
                                              static_cast<unsigned int>(data.size()), 0, 0);
    if (rc != BZ_OK || out_len != size)
      throw InputError(source, where + ": bz2 data does not decompress to its size");
    return out;
  }
  if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
      throw RuntimeError(source, "cannot create an lz4 decompression context");
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(
        ctx, &LZ4F_freeDecompressionContext);
    size_t in_pos = 0, out_pos = 0;
    while (in_pos < data.size()) {
      size_t in_n = data.size() - in_pos, out_n = out.size() - out_pos;
      const size_t rc =
          LZ4F_decompress(ctx, out.data() + out_pos, &out_n, data.data() + in_pos, &in_n, nullptr);
      if (LZ4F_isError(rc)) {
        throw InputError(source, where + ": lz4 data is damaged (" + LZ4F_getErrorName(rc) + ")");
      }
      in_pos += in_n;
      out_pos += out_n;
      if (rc == 0) break;                  // frame complete
      if (in_n == 0 && out_n == 0) break;  // no progress: output full or input ends
    }
    if (out_pos != size)
      throw InputError(source, where + ": lz4 data does not decompress to its size");
    return out;
  }
  throw InputError(
      source, where + ": compression '" + compression + "' (this reader knows none, bz2 and lz4)");
}

}  // namespace

std::vector<Connection> ReadBag(
    std::istream& in, const std::string& source, const ReadOptions& options,
    const std::function<void(const std::vector<Connection>&, const Message&)>& on_message) {
  char magic[sizeof(kMagic) - 1];
  in.read(magic, sizeof(magic));
  if (in.gcount() != static_cast<std::streamsize>(sizeof(magic)) ||
      std::memcmp(magic, kMagic, sizeof(magic)) != 0) {
    if (in.gcount() >= 9 && std::memcmp(magic, "#ROSBAG V", 9) == 0) {
      throw InputError(source,
                       "a ROS bag of another version than 2.0 (re-record or 'rosbag "
                       "fix' it)");
    }
    throw InputError(source, "not a ROS 1 bag (no '#ROSBAG V2.0' line)");
  }
  std::vector<Connection> connections;
  std::map<uint32_t, size_t> by_id;
  std::vector<bool> wanted;
  auto add_connection = [&](const Record& r) {
    const uint32_t id = FieldU32(r.header, "conn", source, r.offset);
    if (by_id.count(id)) return;  // repeated in the index section
    const Fields header = ParseFields(r.data.data(), r.data.size(), source, r.offset);
    Connection c;
    c.id = id;
    c.topic = Field(r.header, "topic", source, r.offset);
    c.type = Field(header, "type", source, r.offset);
    c.md5sum = Field(header, "md5sum", source, r.offset);
    by_id[id] = connections.size();
    connections.push_back(c);
    wanted.push_back(!options.wanted || options.wanted(c));
  };
  auto deliver = [&](const Record& r) {
    const uint32_t id = FieldU32(r.header, "conn", source, r.offset);
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      throw InputError(source, "message at byte " + std::to_string(r.offset) +
                                   " names connection " + std::to_string(id) +
                                   " before any record defines it");
    }
    if (!wanted[it->second]) return;
    const std::string& time = Field(r.header, "time", source, r.offset);
    if (time.size() != 8)
      throw InputError(source,
                       "message at byte " + std::to_string(r.offset) + ": 'time' is not 8 bytes");
    const uint32_t sec = U32(time.data()), nsec = U32(time.data() + 4);
    Message m;
    m.connection = id;
    m.time_ns = uint64_t{sec} * 1000000000u + nsec;
    m.data = &r.data;
    on_message(connections, m);
  };
  auto truncated_error = [&](uint64_t offset, const std::string& what) {
    if (options.strict) {
      throw InputError(source, what + " at byte " + std::to_string(offset) +
                                   " is cut short (the recording did not finish?)");
    }
  };

  StreamSource file(in, sizeof(magic));
  Record r;
  bool truncated = false;
  bool saw_header = false;
  while (NextRecord(file, source, options.max_record_bytes, &r, &truncated)) {
    switch (r.op) {
      case kOpBagHeader:
        saw_header = true;
        break;
      case kOpChunk: {
        const std::string& compression = Field(r.header, "compression", source, r.offset);
        const uint32_t size = FieldU32(r.header, "size", source, r.offset);
        if (size > options.max_record_bytes) {
          throw InputError(source, "chunk at byte " + std::to_string(r.offset) + " of " +
                                       std::to_string(size) +
                                       " bytes, more than the reader's limit");
        }
        const std::string chunk = Decompress(compression, r.data, size, source, r.offset);
        BufferSource inner(chunk);
        Record m;
        bool inner_truncated = false;
        while (NextRecord(inner, source, options.max_record_bytes, &m, &inner_truncated)) {
          m.offset += r.offset;  // for messages: the chunk's offset plus the record's
          if (m.op == kOpConnection)
            add_connection(m);
          else if (m.op == kOpMessage)
            deliver(m);
          // Anything else inside a chunk is skipped (the format allows only these two).
        }
        if (inner_truncated) {
          throw InputError(source,
                           "chunk at byte " + std::to_string(r.offset) + " ends inside a record");
        }
        break;
      }
      case kOpConnection:
        add_connection(r);
        break;
      case kOpMessage:  // a bag written without chunks
        deliver(r);
        break;
      case kOpIndex:
      case kOpChunkInfo:
        break;
      default:
        throw InputError(source, "record at byte " + std::to_string(r.offset) + ": unknown op " +
                                     std::to_string(r.op));
    }
    if (!saw_header) {
      throw InputError(source, "the first record is not the bag header record");
    }
  }
  if (truncated) truncated_error(r.offset, "the record");
  if (!saw_header) throw InputError(source, "no bag header record");
  return connections;
}

}  // namespace hdr3d::rosbag
