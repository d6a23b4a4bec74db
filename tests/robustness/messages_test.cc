// Messages, library noise, validation gaps and determinism (issue 27): every error and warning is
// one line, with file names quoted as git quotes them when they hold control characters and no
// control byte from a file reaching the terminal raw; OpenCV and TBB print nothing of their own;
// every image decoder holds the 2^26-pixel limit (TIFF included); a frame's camera is checked;
// --radiance NAME=FILE with an unknown NAME names the rig; --register names the clouds; and
// hdr3d-calibrate gives the same bytes for any --threads.

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "calib/calib_test_util.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/exr_io.h"
#include "hdr3d/io/frame_io.h"
#include "hdr3d/io/image_io.h"
#include "hdr3d/io/ply_io.h"
#include "hdr3d/io/yaml_io.h"
#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;
using test::Lines;
using test::RunTool;
using test::ScratchDir;

const std::string kExamples = std::string(HDR3D_SOURCE_DIR) + "/examples";

// `path` as one shell word (the names here hold no single quote; a newline inside single quotes
// is part of the word).
std::string Sh(const std::string& path) { return "'" + path + "'"; }

// The error line must be one line that starts with the tool's name.
void ExpectOneLine(const test::ToolResult& r, const std::string& tool) {
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind(tool + ": ", 0), 0u) << r.err;
}

// A tiny two-camera capture (64 x 48 sensors, 2 frames of 2 exposures) by hdr3d-synth, made
// once per process.
class Capture {
 public:
  static const Capture& Get() {
    static Capture capture;
    return capture;
  }
  std::string dir(const std::string& name = "") const { return (root_ / name).string(); }
  const std::string& error() const { return error_; }
  ~Capture() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

 private:
  Capture() : root_(fs::temp_directory_path() / ("hdr3d-messages-" + std::to_string(getpid()))) {
    try {
      fs::remove_all(root_);
      fs::create_directories(root_);
      Rig rig = ReadRigYaml(kExamples + "/rig-two-kinects.yaml");
      auto shrink = [](CameraModel* m, int w, int h) {
        Intrinsics k = m->intrinsics();
        const double s = static_cast<double>(w) / k.width;
        k.fx *= s, k.fy *= s, k.cx = (k.cx + 0.5) * s - 0.5, k.cy = (k.cy + 0.5) * s - 0.5;
        k.skew *= s, k.width = w, k.height = h;
        *m = CameraModel(k, m->distortion());
      };
      for (RigCamera& c : rig.cameras) {
        shrink(&c.colour, 64, 48);
        shrink(&c.depth, 64, 48);
      }
      WriteRigYaml(dir("rig.yaml"), rig);
      const std::string cmd = std::string(HDR3D_TOOLS_DIR) + "/hdr3d-synth --scene " + kExamples +
                              "/scenes/bulb-room.yaml --rig " + dir("rig.yaml") +
                              " --exposures 1,0.25 --frames 2 --supersampling 1 -q -o " +
                              dir("cap") + " >" + dir("synth.log") + " 2>&1";
      if (std::system(cmd.c_str()) != 0)
        error_ = "hdr3d-synth failed: " + test::ReadText(dir("synth.log"));
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  fs::path root_;
  std::string error_;
};

#define REQUIRE_CAPTURE() ASSERT_EQ(Capture::Get().error(), "")

// --- 1. one line, names quoted ------------------------------------------------------------

TEST(Messages, QuoteNameAndEscapeControls) {
  EXPECT_EQ(QuoteName("plain/name.ply"), "plain/name.ply");
  EXPECT_EQ(QuoteName("caf\xc3\xa9.png"), "caf\xc3\xa9.png");  // UTF-8 stays
  EXPECT_EQ(QuoteName("a\nb"), "\"a\\nb\"");
  EXPECT_EQ(QuoteName("a\tb\"c\\d"), "\"a\\tb\\\"c\\\\d\"");
  EXPECT_EQ(QuoteName("\x1b[31mred"), "\"\\033[31mred\"");
  EXPECT_EQ(QuoteName("x\xc2\x9b"
                      "2J"),
            "\"x\\302\\2332J\"");                   // C1 CSI, as UTF-8
  EXPECT_EQ(QuoteName("bad\xff"), "\"bad\\377\"");  // not UTF-8
  EXPECT_EQ(QuoteName("a\"b"), "\"a\\\"b\"");
  EXPECT_EQ(EscapeControls("is 'a\nb' \"q\" \\"), "is 'a\\nb' \"q\" \\");
  EXPECT_EQ(EscapeControls("\x7f\r"), "\\177\\r");
  const InputError e("dir/a\nb.exr", "fie\nld", "reason\x1b]0;t\x07");
  EXPECT_STREQ(e.what(), "\"dir/a\\nb.exr\": field 'fie\\nld': reason\\033]0;t\\a");
  EXPECT_EQ(e.source(), "dir/a\nb.exr");  // the name itself is kept
}

TEST(Messages, NewlineInAFileNameIsQuotedOnOneLine) {
  ScratchDir dir;
  const std::string name = dir / "a\nb.exr";
  const test::ToolResult r = RunTool(dir, "hdr3d-tonemap " + Sh(name) + " -o " + Sh(dir / "t.png"));
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLine(r, "hdr3d-tonemap");
  EXPECT_NE(r.err.find("\"" + dir.path().string() + "/a\\nb.exr\": "), std::string::npos) << r.err;
}

TEST(Messages, TerminalEscapesInANameReachNoTerminal) {
  ScratchDir dir;
  const std::string name = dir / "\x1b[2J\x1b]0;title\x07.ply";
  const test::ToolResult r = RunTool(dir, "hdr3d-info " + Sh(name));
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLine(r, "hdr3d-info");
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\x07'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\\033[2J\\033]0;title\\a.ply\""), std::string::npos) << r.err;
}

TEST(Messages, ControlBytesEchoedFromAFileAreEscaped) {
  // An EXR whose hdr3d_format attribute holds an escape sequence and a bell: the error echoes it.
  ScratchDir dir;
  Imf::Header header(2, 2);
  header.insert("hdr3d_format", Imf::StringAttribute("radi\x1b"
                                                     "c\x07"));
  header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
  std::vector<float> pixels(4, 0.5f);
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), sizeof(float),
                            2 * sizeof(float)));
  {
    Imf::OutputFile file((dir / "r.exr").c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(2);
  }
  const test::ToolResult r =
      RunTool(dir, "hdr3d-tonemap " + dir / "r.exr" + " -o " + dir / "t.png");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLine(r, "hdr3d-tonemap");
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\x07'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'radi\\033c\\a'"), std::string::npos) << r.err;
}

TEST(Messages, UsageErrorsEchoNoControlBytes) {
  ScratchDir dir;
  const test::ToolResult r = RunTool(dir, "hdr3d-info --threads '1\n\x1b[2J' x.ply");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLine(r, "hdr3d-info");
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << r.err;
}

TEST(Messages, InfoQuotesNamesOnStdout) {
  REQUIRE_CAPTURE();
  ScratchDir dir;
  const std::string name = dir / "rig\n.yaml";
  fs::copy_file(Capture::Get().dir("rig.yaml"), name);
  const test::ToolResult r = RunTool(dir, "hdr3d-info " + Sh(name));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Lines(r.out), 1) << r.out;
  EXPECT_EQ(r.out.rfind("\"" + dir.path().string() + "/rig\\n.yaml\": ", 0), 0u) << r.out;
}

// --- 2. library noise ----------------------------------------------------------------------

// A uniform radiance EXR of w x h pixels.
void WriteUniformRadiance(const std::string& path, int w, int h) {
  RadianceImage radiance;
  radiance.light = cv::Mat3f(h, w, cv::Vec3f(0.2f, 0.3f, 0.4f));
  radiance.certainty = cv::Mat1f(h, w, 1.0f);
  WriteRadianceExr(path, radiance);
}

TEST(LibraryNoise, ThreadsAboveTheCoreCountPrintNothing) {
  ScratchDir dir;
  WriteUniformRadiance(dir / "r.exr", 64, 48);
  const test::ToolResult one =
      RunTool(dir, "hdr3d-tonemap " + dir / "r.exr" + " --threads 1 -o " + dir / "one.png");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const test::ToolResult many =
      RunTool(dir, "hdr3d-tonemap " + dir / "r.exr" + " --threads 1000 -o " + dir / "many.png");
  EXPECT_EQ(many.exit_code, 0) << many.err;
  EXPECT_EQ(many.err, "");  // TBB warned: "The number of workers is currently limited to ..."
  EXPECT_EQ(test::ReadText(dir / "one.png"), test::ReadText(dir / "many.png"));
}

TEST(LibraryNoise, AnOpenCvErrorIsOneLine) {
  // OpenCV's Mantiuk operator asserts on a 1 x 1 image; whether or not hdr3d refuses that first,
  // no raw OpenCV text (multi-line, "OpenCV(4.x) /path/file.cpp:NN: error: ...") is printed.
  ScratchDir dir;
  WriteUniformRadiance(dir / "r.exr", 1, 1);
  const test::ToolResult r =
      RunTool(dir, "hdr3d-tonemap " + dir / "r.exr" + " --operator mantiuk -o " + dir / "t.png");
  if (r.exit_code == 0) {
    EXPECT_EQ(r.err, "");
  } else {
    ExpectOneLine(r, "hdr3d-tonemap");
    EXPECT_EQ(r.err.find("OpenCV(4"), std::string::npos) << r.err;
  }
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HDR3D_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define HDR3D_SANITIZED 1
#endif
#endif

// UniformTiff, below.
std::string UniformTiff(uint32_t width, uint32_t height, uint32_t channels = 1);

TEST(LibraryNoise, OutOfMemoryInsideOpenCvSaysSoAndNamesTheFile) {
#ifdef HDR3D_SANITIZED
  GTEST_SKIP() << "the sanitizers reserve terabytes of address space: no address-space limit";
#else
  // A 16-bit RGB TIFF of 8192 x 8192 pixels (just inside the pixel limit) is 50 kB and decodes
  // into 403 MB; a tool's address space is limited to 400 MB (one that decodes a small image
  // needs about 210 MB of it). OpenCV's allocation fails inside cv::imdecode.
  ScratchDir dir;
  test::WriteText(dir / "big.tif", UniformTiff(8192, 8192, 3));
  test::WriteText(dir / "small.tif", UniformTiff(256, 200));
  const auto run = [&](const std::string& image) {
    const std::string cmd = "ulimit -v 400000 && exec " + std::string(HDR3D_TOOLS_DIR) +
                            "/hdr3d-convert-depth --threads 1 " + image + " -o " + dir / "d.exr" +
                            " 2>" + dir / "err" + " </dev/null";
    const int status = std::system(("sh -c '" + cmd + "'").c_str());
    return test::ToolResult{WIFEXITED(status) ? WEXITSTATUS(status) : -1, "",
                            test::ReadText(dir / "err")};
  };
  const test::ToolResult small = run(dir / "small.tif");
  if (small.exit_code != 0) {
    GTEST_SKIP() << "a tool does not run within 400 MB of address space here: " << small.err;
  }
  fs::remove(dir / "d.exr");
  const test::ToolResult r = run(dir / "big.tif");
  EXPECT_EQ(r.exit_code, 1) << r.err;  // a runtime failure, not bad input
  ExpectOneLine(r, "hdr3d-convert-depth");
  EXPECT_NE(r.err.find(dir / "big.tif" + ": out of memory decoding image"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "d.exr"));
#endif
}

// --- 3. the pixel limit ---------------------------------------------------------------------

// A little-endian TIFF of `width` x `height` 16-bit zeros (grey, or RGB when `channels` is 3),
// PackBits-compressed in strips of 64 rows which all point at one compressed strip: ~17 kB for
// 8256 x 8192 grey pixels (135 MB decoded). `width` must be a multiple of 64 (whole 128-byte
// runs per row), `height` more than 64 (several strips: one would be written inline).
std::string UniformTiff(uint32_t width, uint32_t height, uint32_t channels) {
  const uint32_t rows = 64, strips = (height + rows - 1) / rows;
  const uint64_t row_bytes = uint64_t{width} * 2 * channels;
  std::string strip;
  for (uint64_t b = 0; b < row_bytes * rows; b += 128) strip += std::string("\x81\x00", 2);
  std::string out;
  auto u16 = [&](uint32_t v) { out += char(v & 0xFF), out += char((v >> 8) & 0xFF); };
  auto u32 = [&](uint32_t v) { u16(v & 0xFFFF), u16(v >> 16); };
  const uint32_t entries = 10, ifd = 8, bits = ifd + 2 + 12 * entries + 4, offsets = bits + 8,
                 counts = offsets + 4 * strips, data = counts + 4 * strips;
  out += "II*";
  out += '\0';
  u32(ifd);
  u16(entries);
  auto entry = [&](uint16_t tag, uint16_t type, uint32_t count, uint32_t value) {
    u16(tag), u16(type), u32(count);
    if (type == 3 && count == 1) {
      u16(value), u16(0);
    } else {
      u32(value);
    }
  };
  entry(256, 4, 1, width);   // ImageWidth
  entry(257, 4, 1, height);  // ImageLength
  if (channels == 1) {
    entry(258, 3, 1, 16);  // BitsPerSample
  } else {
    entry(258, 3, channels, bits);
  }
  entry(259, 3, 1, 32773);                  // Compression: PackBits
  entry(262, 3, 1, channels == 1 ? 1 : 2);  // PhotometricInterpretation: grey or RGB
  entry(273, 4, strips, offsets);           // StripOffsets
  entry(277, 3, 1, channels);               // SamplesPerPixel
  entry(278, 4, 1, rows);                   // RowsPerStrip
  entry(279, 4, strips, counts);            // StripByteCounts
  entry(284, 3, 1, 1);                      // PlanarConfiguration: contiguous
  u32(0);                                   // no next directory
  for (int i = 0; i < 4; ++i) u16(16);      // BitsPerSample of each channel (and a pad)
  for (uint32_t s = 0; s < strips; ++s) u32(data);
  for (uint32_t s = 0; s < strips; ++s) {
    const uint32_t n = std::min(rows, height - s * rows);
    u32(static_cast<uint32_t>(row_bytes * n / 128 * 2));
  }
  out += strip;
  return out;
}

TEST(PixelLimit, AHandMadeTiffDecodes) {
  // The same making, small: the big one below is a valid TIFF that OpenCV would decode.
  const cv::Mat1w small = DecodeRawDepthImage(UniformTiff(256, 200), DepthImageFormat::kPng16, "t");
  EXPECT_EQ(small.cols, 256);
  EXPECT_EQ(small.rows, 200);
  EXPECT_EQ(cv::countNonZero(small), 0);
}

TEST(PixelLimit, TiffIsRefusedBeforeDecoding) {
  const std::string tiff = UniformTiff(8256, 8192);  // 67.6 M pixels > 2^26
  EXPECT_LT(tiff.size(), 20000u);
  try {
    DecodeRawDepthImage(tiff, DepthImageFormat::kPng16, "big.tif");
    ADD_FAILURE() << "decoded";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "big.tif");
    EXPECT_NE(e.reason().find("8256 x 8192 pixels"), std::string::npos) << e.what();
  }
  ScratchDir dir;
  test::WriteText(dir / "big.tif", tiff);
  const test::ToolResult r =
      RunTool(dir, "hdr3d-convert-depth " + dir / "big.tif" + " -o " + dir / "d.exr");
  EXPECT_EQ(r.exit_code, 2);
  ExpectOneLine(r, "hdr3d-convert-depth");
  EXPECT_NE(r.err.find(dir / "big.tif"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at most 67108864"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "d.exr"));
}

// --- 4. a frame's camera --------------------------------------------------------------------

// A copy of frame YAML `from` with its camera field set to `camera`, beside its images.
std::string FrameOfCamera(const std::string& from, const std::string& camera,
                          const std::string& to) {
  std::string text = test::ReadText(from);
  const size_t at = text.find("camera: ");
  const size_t end = text.find('\n', at);
  text = text.substr(0, at) + "camera: " + camera + text.substr(end);
  test::WriteText(to, text);
  return to;
}

// The capture has kinect0's frames only (sequence mode): a frame of kinect1 is made by copying.
TEST(FrameCamera, MergeImageRefusesFramesOfTwoCameras) {
  REQUIRE_CAPTURE();
  ScratchDir dir;
  const std::string cap = Capture::Get().dir("cap");
  fs::copy_file(cap + "/kinect0/000001.colour.png", dir / "000001.colour.png");
  const std::string second =
      FrameOfCamera(cap + "/kinect0/000001.yaml", "kinect1", dir / "000001.yaml");
  const std::string args = "hdr3d-merge-image --response " + cap + "/gt/response.yaml -o " +
                           dir / "r.exr --frame " + cap + "/kinect0/000000.yaml ";
  test::ToolResult r = RunTool(dir, args + second);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ExpectOneLine(r, "hdr3d-merge-image");
  EXPECT_NE(r.err.find(second + ": field 'camera'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("kinect0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r.exr"));
  r = RunTool(dir, args + cap + "/kinect0/000001.yaml");  // one camera's: merged
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(FrameCamera, BackprojectRefusesAFrameOfAnotherCamera) {
  REQUIRE_CAPTURE();
  ScratchDir dir;
  const std::string cap = Capture::Get().dir("cap");
  fs::copy_file(cap + "/kinect0/000000.colour.png", dir / "000000.colour.png");
  const std::string base =
      "hdr3d-backproject --rig " + Capture::Get().dir("rig.yaml") + " --camera kinect0 --depth " +
      cap + "/gt/kinect0.depth.exr --response " + cap + "/gt/response.yaml -o " + dir / "p.ply";
  // A camera the rig lacks.
  const std::string stray =
      FrameOfCamera(cap + "/kinect0/000000.yaml", "kinect9", dir / "000000.yaml");
  test::ToolResult r = RunTool(dir, base + " --frame " + stray);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ExpectOneLine(r, "hdr3d-backproject");
  EXPECT_NE(r.err.find(stray + ": field 'camera'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("kinect9"), std::string::npos) << r.err;
  // A frame of the rig's other camera given as --camera's.
  const std::string other =
      FrameOfCamera(cap + "/kinect0/000000.yaml", "kinect1", dir / "000000.yaml");
  r = RunTool(dir, base + " --frame " + other);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ExpectOneLine(r, "hdr3d-backproject");
  EXPECT_NE(r.err.find(other + ": field 'camera'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "p.ply"));
  // As kinect1's, it is taken.
  r = RunTool(dir, base + " --frame kinect1=" + other);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(FrameCamera, CaptureFolderFramesMustBeOfTheirCamera) {
  REQUIRE_CAPTURE();
  ScratchDir dir;
  const std::string cap = Capture::Get().dir("cap");
  fs::create_directories(dir / "cap/kinect0");
  for (const auto& e : fs::directory_iterator(cap + "/kinect0")) {
    fs::copy_file(e.path(), dir.path() / "cap/kinect0" / e.path().filename());
  }
  const std::string frame = dir / "cap/kinect0/000001.yaml";
  FrameOfCamera(cap + "/kinect0/000001.yaml", "kinect1", frame);
  const test::ToolResult r = RunTool(dir, "hdr3d-estimate-response --capture " + dir / "cap" +
                                              " --camera kinect0 -o " + dir / "r.yaml");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ExpectOneLine(r, "hdr3d-estimate-response");
  EXPECT_NE(r.err.find(frame + ": field 'camera'"), std::string::npos) << r.err;
}

// --- 5. NAME=FILE with an unknown NAME -------------------------------------------------------

TEST(CameraPairs, AnUnknownCameraIsNamedAsSuch) {
  REQUIRE_CAPTURE();
  ScratchDir dir;
  const std::string cap = Capture::Get().dir("cap"), rig = Capture::Get().dir("rig.yaml");
  const test::ToolResult r =
      RunTool(dir, "hdr3d-backproject --rig " + rig + " --camera kinect0 --depth " + cap +
                       "/gt/kinect0.depth.exr --radiance nosuch=" + cap +
                       "/gt/kinect0.radiance.exr -o " + dir / "p.ply");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ExpectOneLine(r, "hdr3d-backproject");
  EXPECT_NE(r.err.find(rig + ": rig has no camera 'nosuch'"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("no such file"), std::string::npos) << r.err;
}

// --- 6. registration names the clouds ------------------------------------------------------

TEST(Registration, WarningsNameTheCloudFiles) {
  ScratchDir dir;
  PointCloud7 near, far;
  for (int i = 0; i < 200; ++i) {
    Point7 p;
    p.x = 0.01f * (i % 20), p.y = 0.01f * (i / 20), p.z = 1.0f;
    p.certainty = 1.0f, p.light_certainty = 1.0f, p.light_r = p.light_g = p.light_b = 0.5f;
    near.points.push_back(p);
    p.x += 10, p.z += 10;
    far.points.push_back(p);
  }
  WritePly(dir / "near.ply", near);
  WritePly(dir / "far\n.ply", far);
  const test::ToolResult r = RunTool(dir, "hdr3d-merge-cloud --register " + dir / "near.ply" + " " +
                                              Sh(dir / "far\n.ply") + " -o " + dir / "m.ply");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Lines(r.err), 2) << r.err;  // one warning per cloud, one line each
  EXPECT_NE(r.err.find("registration: " + dir / "near.ply" + " overlaps no other"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("registration: \"" + dir.path().string() + "/far\\n.ply\" overlaps"),
            std::string::npos)
      << r.err;
}

// --- 7. calibrate: the same bytes for any --threads -----------------------------------------

// A two-camera capture (4 sensors) of drawn boards: camera 1 sits 3 cm to the right of camera 0,
// each camera's colour and IR images are the same drawing.
void WriteTwoCameraCapture(const std::string& capture, int views) {
  Eigen::Matrix3d k;
  k << 610, 0, 322.5, 0, 608, 236.5, 0, 0, 1;
  calib::Checkerboard board;
  board.square_m = 0.03;
  const std::vector<Pose> poses = test::VariedBoardPoses(board, views);
  Rig rig;
  for (int c = 0; c < 2; ++c) {
    RigCamera cam;
    cam.name = "cam" + std::to_string(c);
    cam.colour = CameraModel({500, 500, 0, 319.5, 239.5, 640, 480}, {});
    cam.depth = cam.colour;
    cam.ref_from_depth.translation = Eigen::Vector3d(0.03 * c, 0, 0);
    rig.cameras.push_back(cam);
    fs::create_directories(capture + "/" + cam.name);
  }
  WriteRigYaml(capture + "/rig.yaml", rig);
  for (int c = 0; c < 2; ++c) {
    const std::string name = "cam" + std::to_string(c);
    for (int v = 0; v < views; ++v) {
      char stem[16];
      std::snprintf(stem, sizeof(stem), "%06d", v);
      Pose camera_from_board = poses[v];
      camera_from_board.translation.x() -= 0.03 * c;
      const cv::Mat1b image = test::DrawBoard(board, k, camera_from_board, {640, 480});
      cv::Mat1w ir;
      image.convertTo(ir, CV_16U, 1023.0 / 255.0);
      cv::Mat colour;
      cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
      FrameInfo info;
      info.camera = name;
      info.index = v;
      info.colour_file = std::string(stem) + ".colour.png";
      info.ir_file = std::string(stem) + ".ir.png";
      cv::imwrite(capture + "/" + name + "/" + info.colour_file, colour);
      cv::imwrite(capture + "/" + name + "/" + info.ir_file, ir);
      WriteFrameYaml(capture + "/" + name + "/" + stem + ".yaml", info);
    }
  }
}

TEST(Determinism, CalibrateGivesTheSameBytesForAnyThreads) {
  ScratchDir dir;
  WriteTwoCameraCapture(dir / "capture", 8);
  std::string first;
  for (const char* threads : {"1", "2", "2", "2", "1"}) {
    const std::string out = dir / (std::string("rig-") + threads + ".yaml");
    const test::ToolResult r =
        RunTool(dir, "hdr3d-calibrate --capture " + dir / "capture" + " --square-m 0.03 -o " + out +
                         " --threads " + threads);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string bytes = test::ReadText(out);
    if (first.empty()) first = bytes;
    EXPECT_EQ(bytes, first) << "--threads " << threads;
  }
}

}  // namespace
}  // namespace hdr3d
