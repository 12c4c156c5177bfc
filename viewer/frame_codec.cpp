// SPDX-License-Identifier: MIT
#include "frame_codec.hpp"

#include <cstring>

namespace lpz::viewer {

// The wire is little-endian; the fields are copied as the host holds them.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the frame encoder assumes a little-endian host");

namespace {
template <typename T>
void put(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out.append(raw, sizeof(T));
}

void put_floats(std::string& out, const std::vector<double>& values) {
  const std::size_t at = out.size();
  out.resize(at + 4 * values.size());
  char* p = out.data() + at;
  for (double v : values) {
    const float f = static_cast<float>(v);
    std::memcpy(p, &f, 4);
    p += 4;
  }
}

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::vector<float> floats(uint32_t count, const char* what) {
    need(4 * static_cast<std::size_t>(count), what);
    std::vector<float> out(count);
    if (count > 0) std::memcpy(out.data(), bytes_.data() + at_, 4 * static_cast<std::size_t>(count));
    at_ += 4 * static_cast<std::size_t>(count);
    return out;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - at_ < n)
      throw std::invalid_argument("frame message of " + std::to_string(bytes_.size()) + " bytes ends inside " + what +
                                  " at byte " + std::to_string(at_));
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};
}  // namespace

FrameEncoder::FrameEncoder(uint64_t step, double sim_time, uint32_t owner_count) {
  bytes_.reserve(4096);
  bytes_.append(kFrameMagic, 4);
  put(bytes_, owner_count);
  put(bytes_, step);
  put(bytes_, sim_time);
  put(bytes_, uint32_t{0});  // the entry count, set by take()
}

void FrameEncoder::add(uint32_t owner, const std::vector<double>& poses, const std::vector<double>& sensors) {
  put(bytes_, owner);
  put(bytes_, static_cast<uint32_t>(poses.size()));
  put(bytes_, static_cast<uint32_t>(sensors.size()));
  put_floats(bytes_, poses);
  put_floats(bytes_, sensors);
  ++entries_;
}

std::string FrameEncoder::take() && {
  std::memcpy(bytes_.data() + 24, &entries_, 4);
  return std::move(bytes_);
}

DecodedFrame decode_frame(const std::string& bytes) {
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kFrameMagic, 4) != 0)
    throw std::invalid_argument("not a frame message: it does not begin with \"LPZF\"");
  Reader in(bytes);
  in.get<uint32_t>("the magic");
  DecodedFrame f;
  f.owner_count = in.get<uint32_t>("the owner count");
  f.step = in.get<uint64_t>("the step");
  f.sim_time = in.get<double>("the sim time");
  const auto entries = in.get<uint32_t>("the entry count");
  for (uint32_t i = 0; i < entries; ++i) {
    FrameEntry e;
    e.owner = in.get<uint32_t>("an entry's owner");
    if (e.owner >= f.owner_count)
      throw std::invalid_argument("frame entry " + std::to_string(i) + " names owner " + std::to_string(e.owner) +
                                  " of a table of " + std::to_string(f.owner_count));
    const auto poses = in.get<uint32_t>("an entry's pose count");
    const auto sensors = in.get<uint32_t>("an entry's sensor count");
    e.poses = in.floats(poses, "an entry's poses");
    e.sensors = in.floats(sensors, "an entry's sensors");
    f.entries.push_back(std::move(e));
  }
  if (!in.done()) throw std::invalid_argument("frame message has bytes after its last entry");
  return f;
}

nlohmann::json frame_to_json(const DecodedFrame& frame, const std::vector<std::string>& owners) {
  auto bodies = nlohmann::json::object(), sensors = nlohmann::json::object();
  for (const auto& e : frame.entries) {
    if (e.owner >= owners.size())
      throw std::invalid_argument("frame names owner " + std::to_string(e.owner) + " of a table of " +
                                  std::to_string(owners.size()) + " known");
    if (!e.poses.empty()) bodies[owners[e.owner]] = e.poses;
    if (!e.sensors.empty()) sensors[owners[e.owner]] = e.sensors;
  }
  return {{"type", "frame"}, {"step", frame.step}, {"sim_time", frame.sim_time}, {"bodies", bodies}, {"sensors", sensors}};
}

}  // namespace lpz::viewer
