// The Slurm executor's reading of what Slurm says: array task lists and job states as
// `scontrol show job` and `sacct` print them (the executor itself runs in slurm/slurm_test.py
// on a real cluster).
#include "harness/slurm.h"

#include <gtest/gtest.h>

namespace asperity::harness {
namespace {

TEST(Slurm, ArrayTaskListsAreReadAsScontrolPrintsThem) {
  EXPECT_EQ(parse_task_ids("3"), (std::vector<int>{3}));
  EXPECT_EQ(parse_task_ids("0-4"), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(parse_task_ids("1,3-5%2"), (std::vector<int>{1, 3, 4, 5}));  // %2: the throttle
  EXPECT_EQ(parse_task_ids("7,9"), (std::vector<int>{7, 9}));
  EXPECT_TRUE(parse_task_ids("(null)").empty());  // an array's summary line names no task
  EXPECT_TRUE(parse_task_ids("").empty());
}

TEST(Slurm, StatesMapToWhatTheHarnessDoes) {
  EXPECT_EQ(parse_task_state("COMPLETED"), TaskState::Completed);
  EXPECT_EQ(parse_task_state("FAILED"), TaskState::Failed);
  EXPECT_EQ(parse_task_state("CANCELLED by 0"), TaskState::Cancelled);  // as sacct says it
  EXPECT_EQ(parse_task_state("TIMEOUT"), TaskState::TimedOut);
  EXPECT_EQ(parse_task_state("DEADLINE"), TaskState::TimedOut);
  for (const char* s : {"NODE_FAIL", "BOOT_FAIL", "PREEMPTED"})
    EXPECT_EQ(parse_task_state(s), TaskState::NodeFailed) << s;  // re-queued
  EXPECT_EQ(parse_task_state("OUT_OF_MEMORY"), TaskState::OutOfMemory);
  for (const char* s : {"PENDING", "RUNNING", "REQUEUED", "COMPLETING", "CONFIGURING", "SUSPENDED"})
    EXPECT_EQ(parse_task_state(s), TaskState::Waiting) << s;
}

}  // namespace
}  // namespace asperity::harness
