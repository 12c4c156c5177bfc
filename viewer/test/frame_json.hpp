// SPDX-License-Identifier: MIT
// For the viewer's tests: a model's frames as a client reads them.
#pragma once

#include "frame_codec.hpp"
#include "scene_model.hpp"

namespace lpz::viewer::test {

// The model's newest frame, decoded as a client would (null when there is none newer).
inline json frame_json(const SceneModel& model, uint64_t& cursor) {
  auto bytes = model.frame_since(cursor);
  return bytes ? frame_to_json(decode_frame(*bytes), model.frame_owners()) : json();
}

}  // namespace lpz::viewer::test
