#pragma once
// A reader of ROS 1 bag files (format version 2.0, http://wiki.ros.org/Bags/Format/2.0): the
// connections (topic, message type, md5sum) and the serialised messages in file order, from
// uncompressed, bz2 and lz4 chunks. Written by hand because Debian 12's librosbag-dev cannot be
// compiled against (its bag.h needs ROS 1's pluginlib, which Debian does not ship; docs/formats.md,
// "ROS bags"). Messages are not deserialised here: capture/ros_messages.h does that.
//
// The reader streams: one chunk is held in memory at a time, so a bag larger than memory can be
// read. It reads the records in order and ignores the index records, so an unindexed bag (a
// recording that was cut short, before 'rosbag reindex') reads too: up to its last complete
// record when not `strict`; `strict` refuses a file that ends inside a record. Errors are
// InputError naming `source`.

#include <cstdint>
#include <functional>
#include <istream>
#include <string>
#include <vector>

namespace hdr3d::rosbag {

struct Connection {
  uint32_t id = 0;
  std::string topic;
  std::string type;    // "sensor_msgs/Image"
  std::string md5sum;  // of the message definition
};

struct Message {
  uint32_t connection = 0;
  uint64_t time_ns = 0;  // the bag's receive time (record header "time"), not the message stamp
  const std::string* data = nullptr;  // the serialised message; valid during the callback only
};

struct ReadOptions {
  // Connections known so far are passed to `wanted`: a message is delivered only when it returns
  // true for the message's connection (null: every message).
  std::function<bool(const Connection&)> wanted;
  bool strict = true;  // a truncated last record is an error (false: reading stops there)
  // Largest record or decompressed chunk accepted, bytes (bags split chunks at ~768 KiB; a
  // single 4K depth image is ~16 MiB).
  uint64_t max_record_bytes = uint64_t{1} << 30;
};

// Every connection of the bag (in the order they appear), delivered messages through `on_message`
// with the connection list as known at that point (a connection record precedes its messages).
// Returns all connections.
std::vector<Connection> ReadBag(
    std::istream& in, const std::string& source, const ReadOptions& options,
    const std::function<void(const std::vector<Connection>&, const Message&)>& on_message);

}  // namespace hdr3d::rosbag
