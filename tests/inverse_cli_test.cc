// Tests of the PEP-row reader and of `padface estimate` (run as a process).
#include <gtest/gtest.h>
