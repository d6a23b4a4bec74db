// `TOOL --batch FILE` (tools/common/tool.h, docs/tools.md "Many jobs in one process", issue 23):
// the jobs of one process write byte-identical outputs to one process per job, a failing job
// stops none of the others, and the line syntax splits as a shell would.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "common/tool.h"
#include "hdr3d/core/error.h"
#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;
using test::Lines;
using test::RunTool;

TEST(SplitJobLine, SplitsAsAShellWould) {
  using tool::SplitJobLine;
  using V = std::vector<std::string>;
  EXPECT_EQ(SplitJobLine("  a.png  b.png\t-o out.exr ", "f:1"),
            (V{"a.png", "b.png", "-o", "out.exr"}));
  EXPECT_EQ(SplitJobLine("--label 'points per pixel' x", "f:1"),
            (V{"--label", "points per pixel", "x"}));
  EXPECT_EQ(SplitJobLine(R"(--label "say \"hi\" \\ now")", "f:1"),
            (V{"--label", R"(say "hi" \ now)"}));
  EXPECT_EQ(SplitJobLine(R"(a\ b 'it''s' "" '')", "f:1"), (V{"a b", "its", "", ""}));
  EXPECT_EQ(SplitJobLine("x'y z'w", "f:1"), (V{"xy zw"}));
  EXPECT_EQ(SplitJobLine("", "f:1"), V{});
  EXPECT_THROW(SplitJobLine("a 'b", "f:1"), InputError);
  EXPECT_THROW(SplitJobLine("a \"b", "f:1"), InputError);
  EXPECT_THROW(SplitJobLine("a \\", "f:1"), InputError);
}

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 4; ++i) {
      cv::Mat1w mm(48, 64, static_cast<uint16_t>(800 + 300 * i));
      mm(i, i) = 0;
      cv::imwrite(dir_ / ("d" + std::to_string(i) + ".png"), mm);
    }
  }
  test::ScratchDir dir_;
};

TEST_F(Batch, JobsWriteWhatSeparateRunsWrite) {
  std::string jobs = "# one job per line\n\n";
  for (int i = 0; i < 4; ++i) {
    const std::string args = dir_ / ("d" + std::to_string(i) + ".png") + " --format png16 -o " +
                             dir_ / ("single" + std::to_string(i) + ".exr");
    ASSERT_EQ(RunTool(dir_, "hdr3d-convert-depth " + args).exit_code, 0);
    jobs += dir_ / ("d" + std::to_string(i) + ".png") + " -o '" +
            dir_ / ("batch " + std::to_string(i) + ".exr") + "'\n";
  }
  test::WriteText(dir_ / "jobs.txt", jobs);
  const test::ToolResult r = RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "jobs.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");  // quiet on success, as every job would be
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(test::ReadText(dir_ / ("single" + std::to_string(i) + ".exr")),
              test::ReadText(dir_ / ("batch " + std::to_string(i) + ".exr")))
        << i;
  }
  // From standard input, with --batch=FILE spelt as one word too.
  std::string stdin_jobs;
  for (int i = 0; i < 4; ++i) {
    stdin_jobs += dir_ / ("d" + std::to_string(i) + ".png") + " -o " +
                  dir_ / ("stdin" + std::to_string(i) + ".exr") + "\n";
  }
  test::WriteText(dir_ / "stdin.txt", stdin_jobs);
  const std::string cmd =
      std::string(HDR3D_TOOLS_DIR) + "/hdr3d-convert-depth --batch=- < " + dir_ / "stdin.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(test::ReadText(dir_ / ("single" + std::to_string(i) + ".exr")),
              test::ReadText(dir_ / ("stdin" + std::to_string(i) + ".exr")))
        << i;
  }
}

TEST_F(Batch, AFailingJobStopsNoOtherAndTheBatchSaysWhich) {
  test::WriteText(dir_ / "jobs.txt", dir_ / "d0.png -o " + dir_ / "a.exr\n" +
                                         dir_ / "missing.png -o " + dir_ / "b.exr\n" +
                                         dir_ / "d2.png --no-such-flag -o " + dir_ / "c.exr\n" +
                                         dir_ / "d3.png -o " + dir_ / "d.exr\n");
  const test::ToolResult r = RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "jobs.txt");
  EXPECT_EQ(r.exit_code, 2);  // the first failure's: a missing input
  EXPECT_TRUE(fs::exists(dir_ / "a.exr"));
  EXPECT_TRUE(fs::exists(dir_ / "d.exr"));
  EXPECT_FALSE(fs::exists(dir_ / "b.exr"));
  EXPECT_FALSE(fs::exists(dir_ / "c.exr"));
  // One line per failed job, then the count with the line numbers.
  EXPECT_EQ(Lines(r.err), 3) << r.err;
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("usage error"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("jobs.txt: 2 of 4 job(s) failed (line 2, 3)"), std::string::npos) << r.err;
}

TEST_F(Batch, RefusesOtherArgumentsNestedBatchesAndBadFiles) {
  test::WriteText(dir_ / "jobs.txt", dir_ / "d0.png -o " + dir_ / "a.exr\n");
  test::ToolResult r =
      RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "jobs.txt" + " -o " + dir_ / "x.exr");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--batch takes no other argument"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "a.exr"));
  test::WriteText(dir_ / "nested.txt", "--batch " + dir_ / "jobs.txt\n");
  r = RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "nested.txt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("a job cannot be a --batch"), std::string::npos) << r.err;
  test::WriteText(dir_ / "quote.txt", dir_ / "d0.png -o 'a.exr\n");
  r = RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "quote.txt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("quote.txt:1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unterminated quote"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "a.exr"));  // nothing runs when the file is bad
  r = RunTool(dir_, "hdr3d-convert-depth --batch " + dir_ / "no-such-jobs.txt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no-such-jobs.txt"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hdr3d
