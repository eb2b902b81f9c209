// The avatar that the synth, render, consistency and retargeting tests draw,
// built once per test binary. For test targets that link padface_synth.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <utility>

#include "padface/synth/avatar.h"

namespace padface::test {

// Never freed: it outlives every test (and the statics that hold renders of
// it). A build failure ends the binary with the reason.
inline const synth::Avatar& TheAvatar() {
  static const synth::Avatar* avatar = [] {
    auto built = synth::Avatar::Build();
    if (!built) {
      std::fprintf(stderr, "padface tests: the avatar: %s\n", built.error().message.c_str());
      std::abort();
    }
    return new synth::Avatar(std::move(*built));
  }();
  return *avatar;
}

}  // namespace padface::test
