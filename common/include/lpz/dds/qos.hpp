// SPDX-License-Identifier: MIT
// Explicit, vendor-neutral QoS. Each adapter maps it to its own policies.
#pragma once

#include <chrono>
#include <cstdint>

namespace lpz::dds {

enum class Reliability { best_effort, reliable };
enum class Durability { volatile_, transient_local };
enum class History { keep_last, keep_all };
// Automatic: the middleware asserts a writer's liveliness while its process runs. Manual by topic:
// each write asserts it, and Writer::assert_liveliness between writes; a reader asking for it
// judges every writer on its own (a Fast DDS reader asking for automatic liveliness takes any
// automatic assertion from any participant for all its automatic writers, so a stopped writer
// stays alive there as long as another process runs).
enum class Liveliness { automatic, manual_by_topic };

struct Qos {
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  History history = History::keep_last;
  int32_t depth = 1;  // for keep_last
  // Liveliness with this lease; zero = infinite. On a writer: it asserts its
  // liveliness within it (automatic: the middleware does; manual by topic: the
  // writer's writes and assert_liveliness calls do). On a reader: the longest lease it accepts
  // (a writer offering none or a longer one does not match), and the reader
  // notices a writer whose process died or went silent within it (see
  // Reader::alive_writers). A reader asking for none tracks no liveliness on
  // Fast DDS (alive_writers stays 0 there), so ask where it matters.
  std::chrono::milliseconds liveliness_lease{0};
  Liveliness liveliness = Liveliness::automatic;  // a reader asking for manual_by_topic needs a writer offering it
  // The writer writes often (a frame every step). With in-process delivery on
  // and no reader in another process matched, it then skips DDS altogether,
  // and hands a remote reader that appears the history it kept (transient
  // local) at its next write. Other writers always write through DDS when
  // transient local, so a remote late joiner gets their history at once.
  bool periodic = false;

  Qos& reliable() { reliability = Reliability::reliable; return *this; }
  Qos& best_effort() { reliability = Reliability::best_effort; return *this; }
  Qos& transient_local() { durability = Durability::transient_local; return *this; }
  Qos& keep_last(int32_t n) { history = History::keep_last; depth = n; return *this; }
  Qos& keep_all() { history = History::keep_all; return *this; }
  Qos& lease(std::chrono::milliseconds ms) { liveliness_lease = ms; liveliness = Liveliness::automatic; return *this; }
  Qos& manual_lease(std::chrono::milliseconds ms) { liveliness_lease = ms; liveliness = Liveliness::manual_by_topic; return *this; }
  Qos& written_often() { periodic = true; return *this; }
};

}  // namespace lpz::dds
