#include "hdr3d/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> g_temp_counter{0};  // uniqueness of temporary names within one process

std::string ErrnoText() { return std::strerror(errno); }

}  // namespace

AtomicOutput::AtomicOutput(std::string target) : target_(std::move(target)) {
  if (target_.empty()) throw InputError("", "output path is empty");
  const fs::path path(target_);
  if (!path.has_filename()) throw InputError(target_, "output path names a directory");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(target_, "output path is a directory");
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    throw RuntimeError(target_, "output directory '" + dir.string() + "' does not exist");
  }
  if (access(dir.c_str(), W_OK) != 0) {
    throw RuntimeError(target_, "output directory '" + dir.string() + "' is not writable");
  }
  temp_path_ = (dir / ("." + path.stem().string() + ".tmp" + std::to_string(getpid()) + "_" +
                       std::to_string(g_temp_counter++) + path.extension().string()))
                   .string();
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
}

void AtomicOutput::Commit() {
  // No fsync: the rename makes the output appear whole or not at all to every process (the
  // guarantee an interrupted batch run needs); durability across a power cut is left to the
  // file system, as fsync per frame costs tens of milliseconds here.
  if (std::rename(temp_path_.c_str(), target_.c_str()) != 0) {
    throw RuntimeError(target_, "cannot rename temporary output into place: " + ErrnoText());
  }
  committed_ = true;
}

void CheckOutputsDistinct(const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs) {
  std::error_code ec;
  for (size_t i = 0; i < outputs.size(); ++i) {
    if (!fs::exists(outputs[i], ec)) {
      // A new file cannot be an input; but two new outputs may still collide by name.
      for (size_t j = 0; j < i; ++j) {
        if (fs::weakly_canonical(outputs[i], ec) == fs::weakly_canonical(outputs[j], ec)) {
          throw InputError(outputs[i], "named twice as an output");
        }
      }
      continue;
    }
    for (const std::string& in : inputs) {
      if (fs::exists(in, ec) && fs::equivalent(in, outputs[i], ec)) {
        throw InputError(outputs[i], "output would overwrite an input; choose another path");
      }
    }
    for (size_t j = 0; j < i; ++j) {
      if (fs::exists(outputs[j], ec) && fs::equivalent(outputs[i], outputs[j], ec)) {
        throw InputError(outputs[i], "named twice as an output");
      }
    }
  }
}

std::string ReadFileBytes(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open for reading: " + ErrnoText());
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw InputError(path, "cannot determine file size");
  if (static_cast<size_t>(size) > max_bytes) {
    throw InputError(path, "file is too large (" + std::to_string(size) + " bytes)");
  }
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  in.read(bytes.data(), size);
  if (!in) throw InputError(path, "read failed: " + ErrnoText());
  return bytes;
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!f) throw RuntimeError(path, "cannot create output: " + ErrnoText());
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) throw RuntimeError(path, "write failed (disk full?): " + ErrnoText());
  }
  out.Commit();
}

}  // namespace hdr3d
