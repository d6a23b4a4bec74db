#pragma once
// Outputs appear whole or not at all: write to a temporary name beside the target, then rename.

#include <string>
#include <vector>

namespace hdr3d {

// Holds a temporary path in the target's directory (same file system, so rename(2) is atomic),
// keeping the target's extension so that extension-driven encoders (cv::imwrite) pick the right
// format. Commit() renames it onto the target; the destructor removes an uncommitted temporary.
class AtomicOutput {
 public:
  // Throws RuntimeError naming `target` when its directory does not exist or is not writable.
  explicit AtomicOutput(std::string target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& target() const { return target_; }
  // Renames the temporary onto the target. Throws RuntimeError on failure.
  void Commit();

 private:
  std::string target_;
  std::string temp_path_;
  bool committed_ = false;
};

// Throws InputError naming the output when any output path names the same file as any input (so
// a tool never overwrites its own input), or when two outputs name the same file.
void CheckOutputsDistinct(const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs);

// Reads a whole file. Throws InputError naming `path` when it is missing, a directory, unreadable
// or larger than `max_bytes`.
std::string ReadFileBytes(const std::string& path, size_t max_bytes = size_t{1} << 32);

// Writes bytes atomically (AtomicOutput). Throws RuntimeError on failure.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace hdr3d
