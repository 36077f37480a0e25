#include <gtest/gtest.h>
#include "field/field.h"
TEST(Field, Dedup) { EXPECT_EQ(asperity::Field::x() + 1.0, asperity::Field::x() + 1.0); }
