#include "hdr3d/io/atomic_file.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> g_temp_counter{0};  // uniqueness of temporary names within one process

std::string ErrnoText(int err = errno) { return std::strerror(err); }

// Interrupt safety. A signal kills a process without running destructors, so an uncommitted
// temporary would stay behind. Every live temporary path is therefore kept in a table that a
// signal handler can walk without allocating or locking: it unlinks them all, restores the
// default action and re-raises, so the process still dies of the signal (exit status 128 + N in
// a shell). The handler is installed when the first AtomicOutput is created, and only for signals
// whose action is still the default: a tool that handles a signal itself (hdr3d-capture stops
// recording cleanly on SIGINT), runs with it ignored (nohup, SIGPIPE ignored) or under a
// sanitizer (which handles the fault signals) keeps its behaviour. The table grows in chunks that
// are never freed (the handler may be walking them); a slot's path buffer is reused.
struct TempSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 live
  char* path = nullptr;       // owned; valid while state == 2
  size_t capacity = 0;
};
constexpr int kSlotsPerChunk = 256;
struct SlotChunk {
  TempSlot slots[kSlotsPerChunk];
  std::atomic<SlotChunk*> next{nullptr};
};
SlotChunk g_first_chunk;
std::atomic<SlotChunk*> g_search_from{&g_first_chunk};  // a chunk likely to have a free slot
std::mutex g_grow_mutex;                                // serialises growth only
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");
static_assert(std::atomic<SlotChunk*>::is_always_lock_free, "the handler walks chunk pointers");

// Every signal whose default action ends the process and that a handler can catch. SIGTRAP is
// left to debuggers; SIGKILL and SIGSTOP cannot be caught. SIGABRT (abort, std::terminate) and the
// fault signals are included: removing temporaries needs only unlink(2), and the re-raised signal
// still dumps core where the default does.
std::vector<int> CleanupSignals() {
  std::vector<int> s = {SIGHUP,  SIGINT,  SIGQUIT, SIGILL,    SIGABRT, SIGBUS,
                        SIGFPE,  SIGSEGV, SIGUSR1, SIGUSR2,   SIGPIPE, SIGALRM,
                        SIGTERM, SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGSYS};
#ifdef SIGIO
  s.push_back(SIGIO);  // = SIGPOLL on Linux
#endif
#ifdef SIGPWR
  s.push_back(SIGPWR);
#endif
#ifdef SIGSTKFLT
  s.push_back(SIGSTKFLT);
#endif
#ifdef SIGRTMIN
  for (int sig = SIGRTMIN; sig <= SIGRTMAX; ++sig) s.push_back(sig);
#endif
  return s;
}

extern "C" void RemoveTemporariesAndReraise(int sig) {
  const int saved_errno = errno;
  for (SlotChunk* c = &g_first_chunk; c != nullptr; c = c->next.load()) {
    for (TempSlot& slot : c->slots) {
      if (slot.state.load() == 2) ::unlink(slot.path);
    }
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
    const std::vector<int> signals = CleanupSignals();
    sigset_t mask;
    sigemptyset(&mask);
    for (int sig : signals) sigaddset(&mask, sig);
    for (int sig : signals) {
      struct sigaction old {};
      if (sigaction(sig, nullptr, &old) != 0) continue;
      if ((old.sa_flags & SA_SIGINFO) != 0 || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = RemoveTemporariesAndReraise;
      sa.sa_mask = mask;
      sigaction(sig, &sa, nullptr);
    }
    return true;
  }();
  (void)installed;
}

bool TryTake(TempSlot& slot, const std::string& path) {
  int expected = 0;
  if (!slot.state.compare_exchange_strong(expected, 1)) return false;
  if (slot.capacity < path.size() + 1) {
    delete[] slot.path;
    slot.path = nullptr;
    slot.capacity = 0;
    try {
      slot.path = new char[path.size() + 1];
    } catch (...) {
      slot.state.store(0);
      throw;
    }
    slot.capacity = path.size() + 1;
  }
  std::memcpy(slot.path, path.c_str(), path.size() + 1);
  slot.state.store(2);
  return true;
}

// Adds `path` to the table; returns its slot (for ReleaseTemporary).
TempSlot* RegisterTemporary(const std::string& path) {
  InstallCleanupHandlers();
  while (true) {
    SlotChunk* const start = g_search_from.load();
    SlotChunk* last = start;
    for (SlotChunk* c = start; c != nullptr; c = c->next.load()) {
      last = c;
      for (TempSlot& slot : c->slots) {
        if (TryTake(slot, path)) {
          g_search_from.store(c);
          return &slot;
        }
      }
    }
    for (SlotChunk* c = &g_first_chunk; c != start; c = c->next.load()) {
      for (TempSlot& slot : c->slots) {
        if (TryTake(slot, path)) {
          g_search_from.store(c);
          return &slot;
        }
      }
    }
    std::lock_guard<std::mutex> lock(g_grow_mutex);
    while (last->next.load() != nullptr) last = last->next.load();
    SlotChunk* grown = new SlotChunk;
    last->next.store(grown);
    g_search_from.store(grown);
  }
}

void ReleaseTemporary(TempSlot* slot) {
  if (slot != nullptr) slot->state.store(0);
}

// Where an output path leads.
struct Target {
  enum class Kind { kFile, kThrough, kDescriptor };
  Kind kind = Kind::kFile;
  std::string path;  // kFile: the regular (or new) file to replace; kThrough: the file to open
  int fd = -1;       // kDescriptor
};

// "/dev/fd/N", "/proc/self/fd/N", "/proc/thread-self/fd/N", "/proc/<this pid>/fd/N" -> N; else -1.
int DescriptorOfPath(const std::string& p) {
  const std::string prefixes[] = {"/dev/fd/", "/proc/self/fd/", "/proc/thread-self/fd/",
                                  "/proc/" + std::to_string(getpid()) + "/fd/"};
  for (const std::string& prefix : prefixes) {
    if (p.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = p.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos) {
      return -1;
    }
    return std::stoi(digits);
  }
  return -1;
}

// Follows symbolic links one by one (so that a link to a file not yet made resolves to that name,
// and the magic links of /proc/self/fd are seen as descriptors, not as the text they read as).
Target ResolveTarget(const std::string& path) {
  Target t;
  if (path == "-") {
    t.kind = Target::Kind::kDescriptor;
    t.fd = STDOUT_FILENO;
    t.path = path;
    return t;
  }
  std::string p = path;
  for (int hops = 0; hops <= 40; ++hops) {
    const int fd = DescriptorOfPath(p);
    if (fd >= 0) {
      t.kind = Target::Kind::kDescriptor;
      t.fd = fd;
      t.path = p;
      return t;
    }
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {  // a new file, or an error the folder checks report
      t.path = p;
      return t;
    }
    if (S_ISLNK(st.st_mode)) {
      std::string link(PATH_MAX, '\0');
      const ssize_t n = ::readlink(p.c_str(), link.data(), link.size());
      if (n <= 0) {
        t.path = p;
        return t;
      }
      link.resize(static_cast<size_t>(n));
      const fs::path l(link);
      p = l.is_absolute() ? link : (fs::path(p).parent_path() / l).string();
      continue;
    }
    t.path = p;
    if (!S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) t.kind = Target::Kind::kThrough;
    return t;
  }
  throw RuntimeError(path, "too many levels of symbolic links");
}

bool IsStdout(const Target& t) { return t.kind == Target::Kind::kDescriptor && t.fd == 1; }

// The folder checks of a regular (or new) target `resolved`, reported against `target`.
void CheckFileTarget(const std::string& target, const std::string& resolved) {
  if (target.empty()) throw InputError("", "output path is empty");
  const fs::path path(resolved);
  if (!path.has_filename()) throw InputError(target, "output path names a directory");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(target, "output path is a directory");
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    throw RuntimeError(target, "output directory '" + dir.string() + "' does not exist");
  }
  if (access(dir.c_str(), W_OK) != 0) {
    throw RuntimeError(target, "output directory '" + dir.string() + "' is not writable");
  }
  long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  if (name_max <= 0) name_max = NAME_MAX;
  if (path.filename().string().size() > static_cast<size_t>(name_max)) {
    throw InputError(target, "file name is longer than " + std::to_string(name_max) + " bytes");
  }
}

// write(2) until done; 0 or the errno of the failure.
int WriteAll(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, std::min<size_t>(size, size_t{1} << 30));
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    data += n;
    size -= static_cast<size_t>(n);
  }
  return 0;
}

std::string WriteFailure(int err) {
  return std::string(err == ENOSPC || err == EDQUOT ? "write failed (disk full): "
                                                    : "write failed: ") +
         ErrnoText(err);
}

// Writes `bytes` into a target that is not replaced: a special file or an open descriptor.
void WriteThrough(const std::string& path, const Target& t, const std::string& bytes) {
  int fd = t.fd;
  if (t.kind == Target::Kind::kThrough) {
    fd = ::open(t.path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) throw RuntimeError(path, "cannot open for writing: " + ErrnoText());
  } else if (fd <= 2) {
    std::fflush(fd == 1 ? stdout : stderr);  // after what the tool printed there
  }
  int err = WriteAll(fd, bytes.data(), bytes.size());
  if (t.kind == Target::Kind::kThrough && ::close(fd) != 0 && err == 0) err = errno;
  if (err == 0) return;
  if (IsStdout(t)) throw RuntimeError("", "cannot write to standard output: " + ErrnoText(err));
  throw RuntimeError(path, WriteFailure(err));
}

void WriteTemporary(const AtomicOutput& out, const std::string& bytes) {
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw RuntimeError(out.target(), "cannot create output: " + ErrnoText());
  int err = WriteAll(fd, bytes.data(), bytes.size());
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) throw RuntimeError(out.target(), WriteFailure(err));
}

std::string FileKind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

}  // namespace

AtomicOutput::AtomicOutput(std::string target) : target_(std::move(target)) {
  if (target_.empty()) throw InputError("", "output path is empty");
  const Target t = ResolveTarget(target_);
  if (t.kind != Target::Kind::kFile) {
    throw InputError(target_, "is not a regular file (it is written through, not replaced)");
  }
  resolved_ = t.path;
  CheckFileTarget(target_, resolved_);
  const fs::path path(resolved_);
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  // A short fixed-length name (at most 10 + 10 + 1 + 10 bytes and the extension), so that any
  // target name up to NAME_MAX works. The extension is kept when short (for a reader of the
  // folder; the encoders no longer need it: every writer encodes in memory).
  std::string ext = path.extension().string();
  if (ext.size() > 16) ext.clear();
  temp_path_ = (dir / (".hdr3d.tmp" + std::to_string(getpid()) + "_" +
                       std::to_string(g_temp_counter++) + ext))
                   .string();
  slot_ = RegisterTemporary(temp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) ::unlink(temp_path_.c_str());
  ReleaseTemporary(static_cast<TempSlot*>(slot_));
}

void AtomicOutput::Commit() {
  // An existing file keeps its mode and, where permitted (root, or a group of the user's own),
  // its owner and group: chown first, as it clears set-user-ID bits that chmod then restores.
  struct stat st {};
  if (::stat(resolved_.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    if (::chown(temp_path_.c_str(), st.st_uid, st.st_gid) != 0) {
      // Not permitted (another user's file): the new file is the writer's, as with sed -i.
      (void)::chown(temp_path_.c_str(), static_cast<uid_t>(-1), st.st_gid);
    }
    (void)::chmod(temp_path_.c_str(), st.st_mode & 07777);
  }
  // No fsync: the rename makes the output appear whole or not at all to every process (the
  // guarantee an interrupted batch run needs); durability across a power cut is left to the
  // file system, as fsync per frame costs tens of milliseconds here.
  if (std::rename(temp_path_.c_str(), resolved_.c_str()) != 0) {
    throw RuntimeError(target_, "cannot rename temporary output into place: " + ErrnoText());
  }
  committed_ = true;
  ReleaseTemporary(static_cast<TempSlot*>(slot_));
  slot_ = nullptr;
}

// --- transactions ---------------------------------------------------------------------------

struct OutputTransaction::Impl {
  struct Through {
    std::string path;
    Target target;
    std::string bytes;
  };
  std::mutex mutex;
  std::vector<Through> throughs;
  std::vector<std::unique_ptr<AtomicOutput>> files;
};

namespace {
std::atomic<OutputTransaction::Impl*> g_transaction{nullptr};
}  // namespace

OutputTransaction::OutputTransaction() : impl_(std::make_unique<Impl>()) {
  Impl* expected = nullptr;
  if (!g_transaction.compare_exchange_strong(expected, impl_.get())) {
    throw std::logic_error("an OutputTransaction is already open");
  }
}

OutputTransaction::~OutputTransaction() {
  Impl* mine = impl_.get();
  g_transaction.compare_exchange_strong(mine, nullptr);
}

void OutputTransaction::Commit() {
  Impl* mine = impl_.get();
  g_transaction.compare_exchange_strong(mine, nullptr);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  // Special files first: they are the ones that can fail now (a full device, a closed pipe);
  // the renames that follow replace the regular outputs only when those succeeded.
  for (Impl::Through& t : impl_->throughs) {
    WriteThrough(t.path, t.target, t.bytes);
    std::string().swap(t.bytes);
  }
  for (std::unique_ptr<AtomicOutput>& f : impl_->files) {
    f->Commit();
    f.reset();
  }
}

// --- checks -----------------------------------------------------------------------------------

void CheckOutputPath(const std::string& path) {
  if (path.empty()) throw InputError("", "output path is empty");
  const Target t = ResolveTarget(path);
  switch (t.kind) {
    case Target::Kind::kDescriptor: {
      const int flags = ::fcntl(t.fd, F_GETFL);
      const int err = errno;
      const bool writable = flags >= 0 && (flags & O_ACCMODE) != O_RDONLY;
      if (writable) return;
      const std::string why = flags < 0 ? ErrnoText(err) : "it is open for reading only";
      if (IsStdout(t)) throw RuntimeError("", "cannot write to standard output: " + why);
      throw RuntimeError(path, "cannot write to descriptor " + std::to_string(t.fd) + ": " + why);
    }
    case Target::Kind::kThrough:
      // Not opened here: opening a FIFO waits for its reader.
      if (::access(t.path.c_str(), W_OK) != 0) {
        throw RuntimeError(path, "cannot open for writing: " + ErrnoText());
      }
      return;
    case Target::Kind::kFile:
      CheckFileTarget(path, t.path);
      return;
  }
}

void CheckOutputFolder(const std::string& dir) {
  if (dir.empty()) throw InputError("", "output folder is empty");
  std::error_code ec;
  fs::path p(dir);
  if (fs::exists(p, ec) && !fs::is_directory(p, ec)) {
    throw InputError(dir, "exists and is not a folder");
  }
  // The folder itself, or the nearest existing parent, in which the rest will be created.
  while (!fs::exists(p, ec)) {
    const fs::path parent = p.parent_path();
    if (parent.empty() || parent == p) {
      p = ".";
      break;
    }
    p = parent;
  }
  if (!fs::is_directory(p, ec)) {
    throw RuntimeError(dir,
                       "cannot create the output folder: '" + p.string() + "' is not a folder");
  }
  if (::access(p.c_str(), W_OK) != 0) {
    throw RuntimeError(dir, p == fs::path(dir) ? "output folder is not writable"
                                               : "cannot create the output folder: '" + p.string() +
                                                     "' is not writable");
  }
}

void CheckOutputsDistinct(const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs) {
  std::error_code ec;
  std::vector<bool> special(outputs.size());
  for (size_t i = 0; i < outputs.size(); ++i) {
    special[i] = ResolveTarget(outputs[i]).kind != Target::Kind::kFile;
  }
  for (size_t i = 0; i < outputs.size(); ++i) {
    if (special[i]) continue;  // written through: nothing is replaced
    if (!fs::exists(outputs[i], ec)) {
      // A new file cannot be an input; but two new outputs may still collide by name.
      for (size_t j = 0; j < i; ++j) {
        if (!special[j] &&
            fs::weakly_canonical(outputs[i], ec) == fs::weakly_canonical(outputs[j], ec)) {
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
      if (!special[j] && fs::exists(outputs[j], ec) && fs::equivalent(outputs[i], outputs[j], ec)) {
        throw InputError(outputs[i], "named twice as an output");
      }
    }
  }
}

void CheckRegularInputFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR || path.empty()) throw InputError(path, "no such file");
    throw InputError(path, "cannot open for reading: " + ErrnoText());
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory, expected a file");
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path, "is not a regular file (" + FileKind(st.st_mode) + ")");
  }
}

std::string ReadFileBytes(const std::string& path, size_t max_bytes) {
  CheckRegularInputFile(path);
  // O_NONBLOCK: should the name have become a FIFO since the check, opening it does not wait.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) throw InputError(path, "cannot open for reading: " + ErrnoText());
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(path, "cannot determine file size");
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path, "is not a regular file (" + FileKind(st.st_mode) + ")");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    throw InputError(path, "file is too large (" + std::to_string(size) + " bytes)");
  }
  std::string bytes(static_cast<size_t>(size), '\0');
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, "read failed: " + ErrnoText());
    }
    if (n == 0) break;  // the file shrank meanwhile
    done += static_cast<size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

namespace {

void WriteOutput(const std::string& path, const std::string& bytes, std::string* movable) {
  if (path.empty()) throw InputError("", "output path is empty");
  const Target t = ResolveTarget(path);
  OutputTransaction::Impl* tx = g_transaction.load();
  if (t.kind == Target::Kind::kFile) {
    auto out = std::make_unique<AtomicOutput>(path);
    WriteTemporary(*out, bytes);
    if (tx == nullptr) {
      out->Commit();
      return;
    }
    std::lock_guard<std::mutex> lock(tx->mutex);
    tx->files.push_back(std::move(out));
    return;
  }
  if (tx == nullptr) {
    WriteThrough(path, t, bytes);
    return;
  }
  std::lock_guard<std::mutex> lock(tx->mutex);
  tx->throughs.push_back({path, t, movable != nullptr ? std::move(*movable) : bytes});
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  WriteOutput(path, bytes, nullptr);
}

void WriteFileAtomically(const std::string& path, std::string&& bytes) {
  WriteOutput(path, bytes, &bytes);
}

}  // namespace hdr3d
