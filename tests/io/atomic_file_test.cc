#include "hdr3d/io/atomic_file.h"

#include <gtest/gtest.h>

#include "hdr3d/core/error.h"
#include "test_util.h"

namespace hdr3d {
namespace {

TEST(AtomicOutput, UncommittedOutputLeavesThePreviousFile) {
  test::ScratchDir dir;
  WriteFileAtomically(dir / "out.txt", "old");
  {
    AtomicOutput out(dir / "out.txt");
    test::WriteText(out.temp_path(), "half-written");
    EXPECT_EQ(out.temp_path().find(".txt"), out.temp_path().size() - 4);  // extension kept
    // destroyed without Commit(): an error happened mid-write
  }
  EXPECT_EQ(test::ReadText(dir / "out.txt"), "old");
  EXPECT_EQ(dir.Count(), 1u);
  WriteFileAtomically(dir / "out.txt", "new");
  EXPECT_EQ(test::ReadText(dir / "out.txt"), "new");
  EXPECT_EQ(dir.Count(), 1u);
}

TEST(AtomicOutput, MissingOrReadOnlyFolderIsARuntimeError) {
  test::ScratchDir dir;
  EXPECT_THROW(AtomicOutput(dir / "nope/out.txt"), RuntimeError);
  EXPECT_THROW(AtomicOutput(dir.path().string()), InputError);  // a directory as the output
}

TEST(CheckOutputsDistinct, RefusesToOverwriteAnInput) {
  test::ScratchDir dir;
  test::WriteText(dir / "in.png", "x");
  EXPECT_THROW(CheckOutputsDistinct({dir / "in.png"}, {dir / "in.png"}), InputError);
  // The same file through another spelling of its path.
  EXPECT_THROW(CheckOutputsDistinct({dir / "in.png"}, {dir.path().string() + "/./in.png"}),
               InputError);
  EXPECT_THROW(CheckOutputsDistinct({}, {dir / "a.exr", dir / "a.exr"}), InputError);
  EXPECT_NO_THROW(CheckOutputsDistinct({dir / "in.png"}, {dir / "out.exr"}));
}

TEST(ReadFileBytes, NamesTheProblem) {
  test::ScratchDir dir;
  EXPECT_THROW(ReadFileBytes(dir / "missing"), InputError);
  EXPECT_THROW(ReadFileBytes(dir.path().string()), InputError);
  test::WriteText(dir / "big", std::string(100, 'x'));
  EXPECT_THROW(ReadFileBytes(dir / "big", 10), InputError);
  EXPECT_EQ(ReadFileBytes(dir / "big").size(), 100u);
}

}  // namespace
}  // namespace hdr3d
