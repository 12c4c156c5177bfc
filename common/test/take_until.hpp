// SPDX-License-Identifier: MIT
// What the DDS-layer tests share: take from a reader until `count` samples came or the time is up;
// wait until a condition holds or the time is up.
#pragma once

#include <chrono>
#include <thread>
#include <vector>

#include "lpz/dds/participant.hpp"

namespace lpz::dds {

template <class T>
std::vector<T> take_until(Reader<T>& reader, std::size_t count, std::chrono::milliseconds timeout) {
  std::vector<T> got;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (got.size() < count && std::chrono::steady_clock::now() < deadline) {
    reader.take(got);
    if (got.size() < count) reader.wait(std::chrono::milliseconds(20));
  }
  return got;
}

template <class Condition>
bool wait_until(std::chrono::milliseconds timeout, Condition condition) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace lpz::dds
