#include <gtest/gtest.h>

#include "padface/core/peps.h"

TEST(Peps, CodesRoundTrip) {
  for (const padface::PepInfo& p : padface::PepTable()) {
    ASSERT_EQ(padface::PepFromCode(p.code), p.id);
  }
}
