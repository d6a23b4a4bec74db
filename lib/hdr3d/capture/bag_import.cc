#include "hdr3d/capture/bag_import.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>

#include "hdr3d/capture/dataset_lists.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/rosbag.h"

namespace hdr3d {
namespace {

constexpr char kFloat32Type[] = "std_msgs/Float32";
constexpr char kFloat32Md5[] = "73fcbf46b49191e672908e50842a83d4";
constexpr char kDepthUnitsSuffix[] = "/option/Depth Units/value";
// The types decoded and their definitions' md5sums: a connection of one of these types with
// another md5sum was recorded with another definition and is refused.
constexpr std::pair<const char*, const char*> kKnownMd5[] = {
    {ros::kImageType, ros::kImageMd5},
    {ros::kCompressedImageType, ros::kCompressedImageMd5},
    {ros::kCameraInfoType, ros::kCameraInfoMd5},
    {ros::kKeyValueType, ros::kKeyValueMd5},
    {kFloat32Type, kFloat32Md5},
};

struct Stamp {
  uint64_t stamp_ns = 0, bag_ns = 0;
};

struct TopicData {
  BagTopicSummary summary;
  std::vector<Stamp> stamps;                             // images
  std::optional<ros::CameraInfo> info;                   // the first CameraInfo
  std::multimap<uint64_t, std::string> exposure_values;  // KeyValue: bag time -> value
  std::optional<float> float_value;                      // the first Float32
};

std::vector<std::string> Components(const std::string& topic) {
  std::vector<std::string> parts;
  size_t i = 0;
  while (i < topic.size()) {
    const size_t j = topic.find('/', i);
    const size_t end = j == std::string::npos ? topic.size() : j;
    if (end > i) parts.push_back(topic.substr(i, end - i));
    i = end + 1;
  }
  return parts;
}

size_t CommonLeading(const std::string& a, const std::string& b) {
  const auto pa = Components(a), pb = Components(b);
  size_t n = 0;
  while (n < pa.size() && n < pb.size() && pa[n] == pb[n]) ++n;
  return n;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool NameSays(const std::string& topic, std::initializer_list<const char*> words) {
  const std::string lower = Lower(topic);
  for (const char* w : words) {
    if (lower.find(w) != std::string::npos) return true;
  }
  return false;
}

std::string ListTopics(const std::vector<const TopicData*>& topics) {
  std::string s;
  for (const TopicData* t : topics) {
    if (!s.empty()) s += ", ";
    s += t->summary.topic + " (" + t->summary.type +
         (t->summary.encoding.empty() ? "" : " " + t->summary.encoding) + ", " +
         std::to_string(t->summary.messages) + ")";
  }
  return s.empty() ? "none" : s;
}

// Among candidates, the one; several -> those whose name says one of `words`; else an error.
const TopicData* ChooseOne(std::vector<const TopicData*> candidates,
                           std::initializer_list<const char*> words, const std::string& path,
                           const std::string& what, const std::string& option) {
  if (candidates.size() > 1) {
    std::vector<const TopicData*> named;
    for (const TopicData* t : candidates) {
      if (NameSays(t->summary.topic, words)) named.push_back(t);
    }
    if (named.size() == 1) return named.front();
    throw InputError(path, "several topics could be the " + what + " (" + ListTopics(candidates) +
                               "): choose one with " + option);
  }
  return candidates.empty() ? nullptr : candidates.front();
}

// The topic of `type` sharing most leading components with `image_topic` (at least one); when
// several tie, an InputError if `option` is given, else none.
const TopicData* Nearest(const std::map<std::string, TopicData>& topics, const char* type,
                         const std::string& image_topic, const std::string& path,
                         const std::string& what, const std::string& option) {
  size_t best = 0;
  std::vector<const TopicData*> tied;
  for (const auto& [name, t] : topics) {
    if (t.summary.type != type) continue;
    const size_t n = CommonLeading(name, image_topic);
    if (n == 0 || n < best) continue;
    if (n > best) tied.clear();
    best = n;
    tied.push_back(&t);
  }
  if (tied.size() > 1) {
    if (option.empty()) return nullptr;
    throw InputError(path, "several " + what + " topics fit " + image_topic + " (" +
                               ListTopics(tied) + "): choose one with " + option);
  }
  return tied.empty() ? nullptr : tied.front();
}

const TopicData& Given(const std::map<std::string, TopicData>& topics, const std::string& topic,
                       std::initializer_list<const char*> types, const std::string& path,
                       const std::string& option) {
  auto it = topics.find(topic);
  std::vector<const TopicData*> all;
  for (const auto& [name, t] : topics) all.push_back(&t);
  if (it == topics.end()) {
    throw InputError(
        path, "has no topic '" + topic + "' (" + option + "); its topics: " + ListTopics(all));
  }
  for (const char* type : types) {
    if (it->second.summary.type == type) return it->second;
  }
  std::string names;
  for (const char* type : types) names += std::string(names.empty() ? "" : " or ") + type;
  throw InputError(path, "topic '" + topic + "' (" + option + ") holds " + it->second.summary.type +
                             ", not " + names);
}

bool IsDepthEncoding(const std::string& e) { return e == "16UC1" || e == "mono16" || e == "32FC1"; }

std::ifstream OpenBag(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot be read");
  return in;
}

uint64_t StampOr(uint64_t stamp_ns, uint64_t bag_ns) { return stamp_ns != 0 ? stamp_ns : bag_ns; }

}  // namespace

BagPlan PlanBagImport(const std::string& path, const BagImportOptions& options) {
  std::ifstream in = OpenBag(path);
  std::map<std::string, TopicData> topics;
  rosbag::ReadOptions read;
  auto on_message = [&](const std::vector<rosbag::Connection>& connections,
                        const rosbag::Message& m) {
    const rosbag::Connection* c = nullptr;
    for (const auto& k : connections) {
      if (k.id == m.connection) c = &k;
    }
    TopicData& t = topics[c->topic];
    t.summary.topic = c->topic;
    t.summary.type = c->type;
    const std::string where = path + ":" + c->topic;
    const size_t index = t.summary.messages++;
    for (const auto& [type, md5] : kKnownMd5) {
      if (c->type == type && c->md5sum != md5) {
        throw InputError(where, "a " + c->type + " of md5sum " + c->md5sum + ", not " + md5 +
                                    " (another definition of the message)");
      }
    }
    if (c->type == ros::kImageType) {
      const ros::Image image = ros::DecodeImage(*m.data, where);
      if (index == 0) t.summary.encoding = image.encoding;
      t.stamps.push_back({StampOr(image.header.stamp_ns, m.time_ns), m.time_ns});
    } else if (c->type == ros::kCompressedImageType) {
      const ros::CompressedImage image = ros::DecodeCompressedImage(*m.data, where);
      if (index == 0) t.summary.encoding = image.format;
      t.stamps.push_back({StampOr(image.header.stamp_ns, m.time_ns), m.time_ns});
    } else if (c->type == ros::kCameraInfoType) {
      if (!t.info) t.info = ros::DecodeCameraInfo(*m.data, where);
    } else if (c->type == ros::kKeyValueType) {
      const ros::KeyValue kv = ros::DecodeKeyValue(*m.data, where);
      if (kv.key == options.exposure_key) t.exposure_values.emplace(m.time_ns, kv.value);
    } else if (c->type == kFloat32Type && !t.float_value) {
      if (m.data->size() != 4) throw InputError(where, "a std_msgs/Float32 that is not 4 bytes");
      float v;
      std::memcpy(&v, m.data->data(), 4);
      t.float_value = v;
    }
  };
  const std::vector<rosbag::Connection> connections = rosbag::ReadBag(in, path, read, on_message);
  for (const auto& c : connections) {  // topics without messages still list
    TopicData& t = topics[c.topic];
    t.summary.topic = c.topic;
    t.summary.type = c.type;
  }

  BagPlan plan;
  for (const auto& [name, t] : topics) plan.topics.push_back(t.summary);

  // The image topics.
  const TopicData* colour = nullptr;
  const TopicData* depth = nullptr;
  if (!options.no_colour) {
    if (!options.colour_topic.empty()) {
      colour = &Given(topics, options.colour_topic, {ros::kImageType, ros::kCompressedImageType},
                      path, "--colour-topic");
      if (colour->summary.type == ros::kImageType && colour->summary.messages > 0 &&
          ros::KindOfEncoding(colour->summary.encoding) != ros::ImageKind::kColour) {
        throw InputError(path, "topic '" + colour->summary.topic +
                                   "' (--colour-topic) is encoded " + colour->summary.encoding +
                                   ", not as colour");
      }
    } else {
      std::vector<const TopicData*> candidates;
      for (const auto& [name, t] : topics) {
        if ((t.summary.type == ros::kImageType &&
             ros::KindOfEncoding(t.summary.encoding) == ros::ImageKind::kColour) ||
            (t.summary.type == ros::kCompressedImageType &&
             t.summary.encoding.find("compressedDepth") == std::string::npos &&
             t.summary.messages > 0)) {
          candidates.push_back(&t);
        }
      }
      colour = ChooseOne(candidates, {"color", "colour", "rgb"}, path, "colour images",
                         "--colour-topic");
    }
  }
  if (!options.no_depth) {
    if (!options.depth_topic.empty()) {
      depth = &Given(topics, options.depth_topic, {ros::kImageType}, path, "--depth-topic");
      if (!IsDepthEncoding(depth->summary.encoding) && depth->summary.messages > 0) {
        throw InputError(path, "topic '" + depth->summary.topic + "' (--depth-topic) is encoded " +
                                   depth->summary.encoding +
                                   ", not as depth (16UC1, mono16 or 32FC1)");
      }
    } else {
      std::vector<const TopicData*> candidates;
      for (const auto& [name, t] : topics) {
        if (t.summary.type == ros::kImageType && IsDepthEncoding(t.summary.encoding) &&
            &t != colour) {
          candidates.push_back(&t);
        }
      }
      depth = ChooseOne(candidates, {"depth"}, path, "depth images", "--depth-topic");
    }
  }
  if (colour == nullptr && depth == nullptr) {
    std::vector<const TopicData*> all;
    for (const auto& [name, t] : topics) all.push_back(&t);
    throw InputError(path, "no colour or depth image topic; its topics: " + ListTopics(all));
  }
  if (colour != nullptr && depth != nullptr && colour == depth) {
    throw InputError(path, "--colour-topic and --depth-topic name the same topic");
  }
  if (colour) plan.colour_topic = colour->summary.topic;
  if (depth) {
    plan.depth_topic = depth->summary.topic;
    plan.depth_is_float = depth->summary.encoding == "32FC1";
  }

  // camera_info.
  if (!options.info_topic.empty()) {
    const TopicData& info =
        Given(topics, options.info_topic, {ros::kCameraInfoType}, path, "--info-topic");
    if (!info.info) throw InputError(path, "topic '" + options.info_topic + "' has no message");
    plan.info_topic = options.info_topic;
    (colour ? plan.colour_info : plan.depth_info) = info.info;
  } else {
    if (colour) {
      if (const TopicData* t = Nearest(topics, ros::kCameraInfoType, colour->summary.topic, path,
                                       "camera_info", "--info-topic");
          t && t->info) {
        plan.colour_info = t->info;
        plan.info_topic = t->summary.topic;
      }
    }
    if (depth) {
      // Only for the registration check when colour has its own: then a tie is no error.
      if (const TopicData* t = Nearest(topics, ros::kCameraInfoType, depth->summary.topic, path,
                                       "camera_info", plan.colour_info ? "" : "--info-topic");
          t && t->info && t->summary.topic != plan.info_topic) {
        plan.depth_info = t->info;
        if (plan.info_topic.empty()) plan.info_topic = t->summary.topic;
      }
    }
  }

  // Exposure metadata (colour only) and depth units.
  const TopicData* exposure = nullptr;
  if (!options.exposure_topic.empty()) {
    exposure =
        &Given(topics, options.exposure_topic, {ros::kKeyValueType}, path, "--exposure-topic");
  } else if (colour) {
    exposure = Nearest(topics, ros::kKeyValueType, colour->summary.topic, path, "metadata",
                       "--exposure-topic");
    if (exposure && exposure->exposure_values.empty()) exposure = nullptr;
  }
  if (exposure) plan.exposure_topic = exposure->summary.topic;
  if (depth && !plan.depth_is_float) {
    const std::vector<std::string> parts = Components(depth->summary.topic);
    for (const auto& [name, t] : topics) {
      if (t.summary.type != kFloat32Type || !t.float_value) continue;
      if (name.size() < sizeof(kDepthUnitsSuffix) - 1 ||
          name.compare(name.size() - (sizeof(kDepthUnitsSuffix) - 1), std::string::npos,
                       kDepthUnitsSuffix) != 0) {
        continue;
      }
      // The same sensor: every component before ".../option" matches the depth topic's.
      const std::vector<std::string> units_parts = Components(name);
      const size_t sensor = units_parts.size() - 3;
      if (CommonLeading(name, depth->summary.topic) < sensor) continue;
      if (!(*t.float_value > 0) || !(*t.float_value < 1)) {
        throw InputError(path, "topic '" + name + "' gives depth units of " +
                                   std::to_string(*t.float_value) + " m");
      }
      plan.depth_units_m = *t.float_value;
      plan.depth_units_topic = name;
    }
  }

  // Pairing.
  auto stamped = [](const TopicData* t) {
    std::vector<capture::StampedFile> list;
    if (t == nullptr) return list;
    for (const Stamp& s : t->stamps) list.push_back({static_cast<double>(s.stamp_ns) * 1e-9, ""});
    return list;
  };
  const auto colour_list = stamped(colour), depth_list = stamped(depth);
  if (colour && depth) {
    for (const auto& a :
         capture::AssociateByTimestamp(depth_list, colour_list, options.max_difference_s)) {
      BagFramePlan f;
      f.depth_message = static_cast<int64_t>(a.a);
      f.colour_message = static_cast<int64_t>(a.b);
      f.stamp_ns = depth->stamps[a.a].stamp_ns;
      plan.frames.push_back(f);
    }
    plan.unpaired_colour = colour_list.size() - plan.frames.size();
    plan.unpaired_depth = depth_list.size() - plan.frames.size();
  } else {
    const TopicData* only = colour ? colour : depth;
    for (size_t i = 0; i < only->stamps.size(); ++i) {
      BagFramePlan f;
      (colour ? f.colour_message : f.depth_message) = static_cast<int64_t>(i);
      f.stamp_ns = only->stamps[i].stamp_ns;
      plan.frames.push_back(f);
    }
    std::stable_sort(
        plan.frames.begin(), plan.frames.end(),
        [](const BagFramePlan& a, const BagFramePlan& b) { return a.stamp_ns < b.stamp_ns; });
  }
  if (plan.frames.empty()) {
    throw InputError(path, "no depth image has a colour image within --max-difference-s " +
                               std::to_string(options.max_difference_s) + " s (" +
                               std::to_string(depth_list.size()) + " depth, " +
                               std::to_string(colour_list.size()) + " colour)");
  }
  for (BagFramePlan& f : plan.frames) {
    if (f.colour_message < 0 || exposure == nullptr) continue;
    const uint64_t bag_ns = colour->stamps[static_cast<size_t>(f.colour_message)].bag_ns;
    auto it = exposure->exposure_values.find(bag_ns);
    if (it == exposure->exposure_values.end()) {
      ++plan.colour_without_exposure;
      continue;
    }
    const char* begin = it->second.c_str();
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin || *end != '\0' || !(v > 0) || !std::isfinite(v)) {
      throw InputError(path + ":" + exposure->summary.topic, options.exposure_key,
                       "'" + it->second + "' is not a positive exposure");
    }
    f.exposure_s = v * options.exposure_unit_s;
  }
  return plan;
}

void ReadBagImages(const std::string& path, const BagPlan& plan,
                   const std::function<void(const BagImage&)>& on_image) {
  std::ifstream in = OpenBag(path);
  // Message index within its topic -> frame.
  std::vector<int64_t> colour_frame, depth_frame;
  for (size_t i = 0; i < plan.frames.size(); ++i) {
    const BagFramePlan& f = plan.frames[i];
    if (f.colour_message >= 0) {
      if (colour_frame.size() <= static_cast<size_t>(f.colour_message))
        colour_frame.resize(static_cast<size_t>(f.colour_message) + 1, -1);
      colour_frame[static_cast<size_t>(f.colour_message)] = static_cast<int64_t>(i);
    }
    if (f.depth_message >= 0) {
      if (depth_frame.size() <= static_cast<size_t>(f.depth_message))
        depth_frame.resize(static_cast<size_t>(f.depth_message) + 1, -1);
      depth_frame[static_cast<size_t>(f.depth_message)] = static_cast<int64_t>(i);
    }
  }
  size_t colour_seen = 0, depth_seen = 0;
  rosbag::ReadOptions read;
  read.wanted = [&](const rosbag::Connection& c) {
    return c.topic == plan.colour_topic || c.topic == plan.depth_topic;
  };
  rosbag::ReadBag(
      in, path, read,
      [&](const std::vector<rosbag::Connection>& connections, const rosbag::Message& m) {
        const rosbag::Connection* c = nullptr;
        for (const auto& k : connections) {
          if (k.id == m.connection) c = &k;
        }
        const bool is_depth = c->topic == plan.depth_topic;
        const size_t index = is_depth ? depth_seen++ : colour_seen++;
        const std::vector<int64_t>& frames = is_depth ? depth_frame : colour_frame;
        if (index >= frames.size() || frames[index] < 0) return;
        const std::string where = path + ":" + c->topic;
        BagImage out;
        out.frame = static_cast<size_t>(frames[index]);
        out.depth = is_depth;
        if (c->type == ros::kCompressedImageType) {
          ros::CompressedImage image = ros::DecodeCompressedImage(*m.data, where);
          const std::string format = Lower(image.format);
          if (format.find("png") != std::string::npos) {
            out.extension = ".png";
          } else if (format.find("jpeg") != std::string::npos ||
                     format.find("jpg") != std::string::npos) {
            out.extension = ".jpg";
          } else {
            throw InputError(where, "format", "'" + image.format + "' (hdr3d reads jpeg and png)");
          }
          out.encoded = std::move(image.data);
        } else {
          const ros::Image image = ros::DecodeImage(*m.data, where);
          cv::Mat mat = ros::ImageToMat(image, where);
          if (is_depth) {
            if (!IsDepthEncoding(image.encoding)) {
              throw InputError(where, "encoding",
                               "'" + image.encoding + "' is not a depth encoding");
            }
            if (mat.type() == CV_32FC1) {
              cv::Mat1w mm(mat.rows, mat.cols);
              for (int y = 0; y < mat.rows; ++y) {
                const float* src = mat.ptr<float>(y);
                uint16_t* dst = mm.ptr<uint16_t>(y);
                for (int x = 0; x < mat.cols; ++x) {
                  const double v = std::round(double{src[x]} * 1000.0);
                  dst[x] = v >= 1 && v <= 65535 ? static_cast<uint16_t>(v) : 0;
                }
              }
              mat = mm;
            }
          } else if (mat.channels() != 3) {
            throw InputError(where, "encoding",
                             "'" + image.encoding + "' is not a colour encoding");
          }
          out.image = mat;
        }
        on_image(out);
      });
}

}  // namespace hdr3d
