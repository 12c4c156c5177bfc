#pragma once
namespace lpz {
const char* version();       // e.g. "0.1.0"
const char* git_revision();  // `git describe --always --dirty` at configure time
}  // namespace lpz
