#include "hdr3d/io/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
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

// Interrupt safety. SIGINT, SIGTERM and SIGHUP kill a process without running destructors, so an
// uncommitted temporary would stay behind. Every live temporary path is therefore kept in a
// fixed table that a signal handler can walk without allocating or locking: it unlinks them
// all, restores the default action and re-raises, so the process still dies of the signal (exit
// status 128 + N in a shell). The handler is installed when the first AtomicOutput is created,
// and only for signals whose action is still the default: a tool that handles a signal itself
// (hdr3d-capture stops recording cleanly on SIGINT) or runs with it ignored (nohup) keeps its
// behaviour. A crash (SIGSEGV, abort) can still leave a temporary; the target is never partial.
constexpr int kTempSlots = 256;          // live temporaries tracked at once (beyond: not removed)
constexpr size_t kTempPathBytes = 4096;  // PATH_MAX
struct TempSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled or cleared, 2 live
  char path[kTempPathBytes];
};
TempSlot g_temp_slots[kTempSlots];
constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

extern "C" void RemoveTemporariesAndReraise(int sig) {
  const int saved_errno = errno;
  for (TempSlot& slot : g_temp_slots) {
    if (slot.state.load() == 2) ::unlink(slot.path);
  }
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  errno = saved_errno;
  raise(sig);  // delivered with the default action as soon as this handler returns
}

void InstallCleanupHandlers() {
  static const bool installed = [] {
    for (int sig : kCleanupSignals) {
      struct sigaction old {};
      if (sigaction(sig, nullptr, &old) != 0) continue;
      if ((old.sa_flags & SA_SIGINFO) != 0 || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = RemoveTemporariesAndReraise;
      sigemptyset(&sa.sa_mask);
      for (int other : kCleanupSignals) sigaddset(&sa.sa_mask, other);
      sigaction(sig, &sa, nullptr);
    }
    return true;
  }();
  (void)installed;
}

// Adds `path` to the table (silently not, when the table is full or the path too long).
void RegisterTemporary(const std::string& path) {
  InstallCleanupHandlers();
  if (path.size() >= kTempPathBytes) return;
  for (TempSlot& slot : g_temp_slots) {
    int expected = 0;
    if (slot.state.compare_exchange_strong(expected, 1)) {
      std::memcpy(slot.path, path.c_str(), path.size() + 1);
      slot.state.store(2);
      return;
    }
  }
}

// Removes `path` from the table (after it was renamed or unlinked). Temporary names are unique
// within the process (pid and counter), so the first live slot holding it is its own.
void ReleaseTemporary(const std::string& path) {
  for (TempSlot& slot : g_temp_slots) {
    int expected = 2;
    if (slot.state.load() != 2 || std::strncmp(slot.path, path.c_str(), kTempPathBytes) != 0)
      continue;
    if (slot.state.compare_exchange_strong(expected, 0)) return;
  }
}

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
  RegisterTemporary(temp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
  ReleaseTemporary(temp_path_);
}

void AtomicOutput::Commit() {
  // No fsync: the rename makes the output appear whole or not at all to every process (the
  // guarantee an interrupted batch run needs); durability across a power cut is left to the
  // file system, as fsync per frame costs tens of milliseconds here.
  if (std::rename(temp_path_.c_str(), target_.c_str()) != 0) {
    throw RuntimeError(target_, "cannot rename temporary output into place: " + ErrnoText());
  }
  committed_ = true;
  ReleaseTemporary(temp_path_);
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
