// SPDX-License-Identifier: MIT
#include "frame_codec.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "scene_model.hpp"

namespace lpz::viewer {
namespace {

std::vector<float> as_floats(const std::vector<double>& values) { return {values.begin(), values.end()}; }

// The layout of docs/viewer.md, byte for byte (the page's and other clients' decoders rely on it, not on ours).
TEST(FrameCodec, TheLayoutIsTheDocumentedOne) {
  FrameEncoder encoder(0x0102030405060708ull, 0.5, 3);
  encoder.add(2, {1.0}, {-2.0});
  const std::string bytes = std::move(encoder).take();
  const unsigned char expected[] = {
      'L', 'P', 'Z', 'F',                              // magic
      3, 0, 0, 0,                                      // owner table length
      8, 7, 6, 5, 4, 3, 2, 1,                          // step, little-endian
      0, 0, 0, 0, 0, 0, 0xE0, 0x3F,                    // sim time 0.5 (float64)
      1, 0, 0, 0,                                      // entries
      2, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0,              // owner 2, P = 1, S = 1
      0, 0, 0x80, 0x3F, 0, 0, 0, 0xC0};                // 1.0f, -2.0f
  ASSERT_EQ(bytes.size(), sizeof expected);
  EXPECT_EQ(std::memcmp(bytes.data(), expected, sizeof expected), 0);
}

TEST(FrameCodec, RoundTripKeepsStepTimeOwnersAndFloat32Values) {
  const std::vector<double> poses = {1.25, -2.5, 0.1, 0, 0, 0.7071067811865476, 0.7071067811865476,
                                     3.0,  4.0,  0.5, 0, 0, 0, 1};
  const std::vector<double> sensors = {0.3, 0.75};
  FrameEncoder encoder(12345678901ull, 123456.789, 3);
  encoder.add(2, poses, sensors);
  encoder.add(0, {5, 6, 7, 0, 0, 0, 1}, {});
  const std::string bytes = std::move(encoder).take();
  EXPECT_EQ(bytes.size(), kFrameHeaderBytes + 12 + 4 * 16 + 12 + 4 * 7);
  EXPECT_EQ(bytes.size() % 4, 0u) << "a page lays Float32Arrays over the message";

  const auto f = decode_frame(bytes);
  EXPECT_EQ(f.owner_count, 3u);
  EXPECT_EQ(f.step, 12345678901ull);
  EXPECT_EQ(f.sim_time, 123456.789);
  ASSERT_EQ(f.entries.size(), 2u);
  EXPECT_EQ(f.entries[0].owner, 2u);
  EXPECT_EQ(f.entries[0].poses, as_floats(poses));
  EXPECT_EQ(f.entries[0].sensors, as_floats(sensors));
  EXPECT_EQ(f.entries[1].owner, 0u);
  EXPECT_EQ(f.entries[1].poses, std::vector<float>({5, 6, 7, 0, 0, 0, 1}));
  EXPECT_TRUE(f.entries[1].sensors.empty());

  const auto j = frame_to_json(f, {"r0", "arena", "r2"});
  EXPECT_EQ(j["type"], "frame");
  EXPECT_EQ(j["step"], 12345678901ull);
  EXPECT_EQ(j["bodies"]["r0"], json({5, 6, 7, 0, 0, 0, 1}));
  EXPECT_EQ(j["bodies"]["r2"].size(), 14u);
  EXPECT_EQ(j["sensors"]["r2"], json({0.3f, 0.75f}));
  EXPECT_FALSE(j["sensors"].contains("r0")) << "no sensors sent, none decoded";
  EXPECT_THROW(frame_to_json(f, {"r0"}), std::invalid_argument);
}

TEST(FrameCodec, ABadMessageIsNamedNotRead) {
  FrameEncoder encoder(1, 0.01, 1);
  encoder.add(0, {1, 2, 3, 0, 0, 0, 1}, {0.5});
  const std::string good = std::move(encoder).take();
  EXPECT_NO_THROW(decode_frame(good));

  auto message_of = [](const std::string& bytes) {
    try {
      decode_frame(bytes);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message_of("{\"type\":\"frame\"}").find("does not begin with \"LPZF\""), std::string::npos);
  EXPECT_NE(message_of(good.substr(0, good.size() - 4)).find("ends inside an entry's sensors"), std::string::npos);
  EXPECT_NE(message_of(good.substr(0, 20)).find("ends inside the sim time"), std::string::npos);
  EXPECT_NE(message_of(good + "xxxx").find("bytes after its last entry"), std::string::npos);
  std::string past = good;
  const uint32_t owner = 1;  // the table has 1 owner: index 1 is past it
  std::memcpy(past.data() + kFrameHeaderBytes, &owner, 4);
  EXPECT_NE(message_of(past).find("names owner 1 of a table of 1"), std::string::npos);
}

TEST(FrameCodec, TheModelEncodesAFrameOnceForEveryClientAndAnnouncesItsOwners) {
  SceneModel model;
  BodyPoses b;
  b.owner_id = "arena";
  b.step = 3;
  b.poses = {1, 1, 1, 0, 0, 0, 1};
  model.set_body_poses(b);
  uint64_t first = 0, second = 0, announcements = 0;
  auto a = model.frame_since(first), c = model.frame_since(second);
  ASSERT_TRUE(a);
  EXPECT_EQ(a.get(), c.get()) << "one encoded frame shared by both clients";
  auto news = model.announcements_since(announcements);
  ASSERT_EQ(news.size(), 1u);
  EXPECT_EQ(json::parse(news[0]), json({{"type", "owners"}, {"owners", {"arena"}}}));

  b.owner_id = "r0";
  model.set_body_poses(b);
  news = model.announcements_since(announcements);
  ASSERT_EQ(news.size(), 1u) << "the grown table is announced";
  EXPECT_EQ(json::parse(news[0])["owners"], json({"arena", "r0"}));
  auto f = decode_frame(*model.frame_since(first));
  EXPECT_EQ(f.owner_count, 2u);
  EXPECT_EQ(f.entries.size(), 2u);
  EXPECT_NE(model.frame_since(second).get(), a.get()) << "a new version, a new encoding";
}

}  // namespace
}  // namespace lpz::viewer
