// SPDX-License-Identifier: MIT
// The page's per-frame poses as one binary WebSocket message: the layout is
// documented in docs/viewer.md (section "Frames"), for anyone who writes a
// client of their own. Little-endian, every field 4-byte aligned so a page can
// lay Float32Arrays over the message without copying it.
//
//   offset  size  field
//   0       4     "LPZF"
//   4       4     uint32  owners: length of the owner table the indices refer to
//   8       8     uint64  step
//   16      8     float64 sim_time
//   24      4     uint32  entries
//   28            entries, each: uint32 owner index, uint32 pose values P (7 per
//                 body: x y z qx qy qz qw), uint32 sensor values S, then P and S float32s
//
// The owner table (robot ids and world names, by index) comes apart, as the
// JSON "owners" message, whenever it grows.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpz::viewer {

inline constexpr char kFrameMagic[4] = {'L', 'P', 'Z', 'F'};
inline constexpr std::size_t kFrameHeaderBytes = 28;

// Builds one frame's message: the header, then add() per owner, then std::move(encoder).take().
class FrameEncoder {
 public:
  FrameEncoder(uint64_t step, double sim_time, uint32_t owner_count);
  void add(uint32_t owner, const std::vector<double>& poses, const std::vector<double>& sensors);
  std::string take() &&;  // once: the message leaves the encoder

 private:
  std::string bytes_;
  uint32_t entries_ = 0;
};

// A frame as read back (tests, C++ clients).
struct FrameEntry {
  uint32_t owner = 0;
  std::vector<float> poses;
  std::vector<float> sensors;
};
struct DecodedFrame {
  uint32_t owner_count = 0;
  uint64_t step = 0;
  double sim_time = 0;
  std::vector<FrameEntry> entries;
};

// Throws std::invalid_argument naming what is wrong (magic, a length past the end, an owner past the table).
DecodedFrame decode_frame(const std::string& bytes);

// The frame as the page's code holds it: {"type": "frame", "step", "sim_time", "bodies": {owner: [7 per body]},
// "sensors": {robot: [...]}}, owners named by the owner table. Throws std::invalid_argument for an index past it.
nlohmann::json frame_to_json(const DecodedFrame& frame, const std::vector<std::string>& owners);

}  // namespace lpz::viewer
