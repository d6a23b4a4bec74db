#pragma once
// Outputs appear whole or not at all: write to a temporary name beside the target, then rename.
// What an output path means (docs/tools.md, "Outputs"):
// - "-" is standard output; "/dev/stdout", "/dev/fd/N" and "/proc/self/fd/N" are that open
//   descriptor (written to it, as a shell's redirection does);
// - an existing target that is not a regular file (a character or block device such as /dev/null
//   or /dev/full, a FIFO, a socket), directly or through symbolic links, is written through:
//   opened and written in place, never replaced; a write error (ENOSPC on /dev/full) is an error;
// - a symbolic link to a regular file (or to a name not yet taken) keeps the link: the file it
//   points to is replaced, with the temporary beside that file (as `sed -i --follow-symlinks`);
// - a regular file is replaced by rename(2), keeping its mode and, where permitted, its owner.

#include <memory>
#include <string>
#include <vector>

namespace hdr3d {

// Holds a temporary path beside a regular (or not yet existing) target, on the same file system
// so that rename(2) is atomic. The name is short and fixed-length (".hdr3d.tmp<pid>_<n>" plus the
// target's extension when that is short), so any target name up to NAME_MAX works. Commit()
// renames it onto the target; the destructor removes an uncommitted temporary, and so does every
// catchable terminating signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGALRM, SIGUSR1/2,
// SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGIO, SIGPWR, SIGSYS, SIGABRT, the fault signals and the
// real-time signals) whose action is still the default: the handler unlinks every live temporary,
// restores the default action and re-raises, so the process still dies of the signal.
class AtomicOutput {
 public:
  // Throws RuntimeError naming `target` when its directory does not exist or is not writable,
  // InputError when it is a directory or not a regular file (WriteFileAtomically writes those
  // through).
  explicit AtomicOutput(std::string target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& target() const { return target_; }
  // The file the rename replaces: `target` with its symbolic links resolved.
  const std::string& resolved_target() const { return resolved_; }
  // Gives the temporary the existing target's mode and owner (when permitted), then renames it
  // onto the target. Throws RuntimeError on failure.
  void Commit();

 private:
  std::string target_;
  std::string resolved_;
  std::string temp_path_;
  void* slot_ = nullptr;  // its entry in the signal handler's table
  bool committed_ = false;
};

// While an OutputTransaction is open, WriteFileAtomically (and so every hdr3d writer) writes
// temporaries but renames none of them, and keeps what goes to special files in memory: Commit()
// then writes the special files and renames every temporary in the order written, and the
// destructor of an uncommitted transaction removes them all. A run that fails therefore leaves
// every existing output as it was. One transaction at a time per process (Tool::Run opens it).
class OutputTransaction {
 public:
  OutputTransaction();  // throws std::logic_error when one is already open
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  // Throws RuntimeError on the first output that cannot be written or renamed (those before it
  // are in place; the rest are removed).
  void Commit();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Checks an output path before any work: "-" and /dev/fd descriptors must be open for writing,
// an existing special file writable, and otherwise the (link-resolved) target not a directory,
// its name within NAME_MAX and its folder existing and writable. Throws RuntimeError (folder
// missing or not writable, descriptor not writable) or InputError (a directory, a name too long).
void CheckOutputPath(const std::string& path);

// Checks an output folder that a tool creates when missing: it must be a folder and writable, or
// its nearest existing parent a writable folder. Throws InputError (not a folder) or RuntimeError.
void CheckOutputFolder(const std::string& dir);

// Throws InputError naming the output when any output path names the same file as any input (so
// a tool never overwrites its own input), or when two outputs name the same regular file. Special
// files ("-", devices, FIFOs) may be named more than once.
void CheckOutputsDistinct(const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs);

// Throws InputError naming `path` when it is missing, a directory, or not a regular file (a
// FIFO, a device: refused rather than waited on or read without end), directly or through links.
void CheckRegularInputFile(const std::string& path);

// Reads a whole file. Throws InputError naming `path` when it is missing, a directory, not a
// regular file, unreadable or larger than `max_bytes`.
std::string ReadFileBytes(const std::string& path, size_t max_bytes = size_t{1} << 32);

// Writes bytes atomically (AtomicOutput), or through a special file (see the top of this
// header); deferred while an OutputTransaction is open. Throws RuntimeError on failure.
void WriteFileAtomically(const std::string& path, const std::string& bytes);
void WriteFileAtomically(const std::string& path, std::string&& bytes);

}  // namespace hdr3d
