#pragma once
// Hash64: the 64-bit hash the tracking caches (shape model, face detector)
// check their files with. Private to tracking/src.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace padface::tracking {

// 64-bit hash of a byte stream: four independent multiply-rotate lanes over
// 32-byte blocks (a few GB/s), then a splitmix64 finaliser. Detects a changed
// or damaged file; not cryptographic.
class Hash64 {
 public:
  void Update(const unsigned char* p, size_t n) {
    total_ += n;
    while (n > 0) {
      if (tail_n_ == 0 && n >= 32) {
        const size_t blocks = n / 32;
        for (size_t b = 0; b < blocks; ++b) Block(p + 32 * b);
        p += 32 * blocks;
        n -= 32 * blocks;
        continue;
      }
      const size_t take = std::min(n, 32 - tail_n_);
      std::memcpy(tail_ + tail_n_, p, take);
      tail_n_ += take;
      p += take;
      n -= take;
      if (tail_n_ == 32) {
        Block(tail_);
        tail_n_ = 0;
      }
    }
  }
  uint64_t Final() const {
    Hash64 h = *this;
    if (h.tail_n_ > 0) {
      std::memset(h.tail_ + h.tail_n_, 0, 32 - h.tail_n_);
      h.Block(h.tail_);
    }
    uint64_t x = h.total_;
    for (uint64_t v : h.v_) x = SplitMix(x ^ v);
    return x;
  }

 private:
  static uint64_t Rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
  static uint64_t SplitMix(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  void Block(const unsigned char* p) {
    for (int k = 0; k < 4; ++k) {
      uint64_t w;
      std::memcpy(&w, p + 8 * k, 8);
      v_[k] = Rotl(v_[k] ^ (w * 0x9E3779B97F4A7C15ull), 31) * 0xC2B2AE3D27D4EB4Full;
    }
  }
  uint64_t v_[4] = {0x243F6A8885A308D3ull, 0x13198A2E03707344ull, 0xA4093822299F31D0ull,
                    0x082EFA98EC4E6C89ull};
  uint64_t total_ = 0;
  unsigned char tail_[32] = {};
  size_t tail_n_ = 0;
};

}  // namespace padface::tracking
