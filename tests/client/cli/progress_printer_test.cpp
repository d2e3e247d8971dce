// ProgressPrinter off a terminal (stderr redirected, as in a log): one "stage: N%" line per
// 10 % step reached (from 10 %), 100 % once, a new stage starting its own count, and Finish
// adds nothing.
#include "client/cli/progress_printer.h"

#include <gtest/gtest.h>

#include <string>

namespace symscan::cli {
namespace {

// What `feed` prints on a redirected stderr (the printer is made after the redirection, so
// it sees no terminal).
template <typename Feed>
std::string Printed(Feed feed) {
  ::testing::internal::CaptureStderr();
  {
    ProgressPrinter printer;
    feed(printer);
    printer.Finish();
  }
  return ::testing::internal::GetCapturedStderr();
}

TEST(ProgressPrinterTest, OneLinePerTenPercentOffATerminal) {
  const std::string out = Printed([](ProgressPrinter& p) {
    for (int percent = 0; percent <= 100; ++percent) p("normals", percent);
  });
  std::string expected;
  for (int percent = 10; percent <= 100; percent += 10) expected += "normals: " + std::to_string(percent) + "%\n";
  EXPECT_EQ(out, expected);
}

TEST(ProgressPrinterTest, ALineForEachTenPercentStepReached) {
  const std::string out = Printed([](ProgressPrinter& p) {
    p("read", 3);   // below the first step
    p("read", 7);
    p("read", 35);  // 10 and 20 were never reported: one line for the step reached
    p("read", 38);
    p("read", 100);
    p("read", 100);  // 100 % once
  });
  EXPECT_EQ(out, "read: 35%\nread: 100%\n");
}

TEST(ProgressPrinterTest, ANewStageStartsItsOwnCount) {
  const std::string out = Printed([](ProgressPrinter& p) {
    p("read", 50);
    p("kd_tree", 50);  // the same percent, but a new stage
    p("kd_tree", 55);
    p("read", 55);     // back to an earlier stage: new again
  });
  EXPECT_EQ(out, "read: 50%\nkd_tree: 50%\nread: 55%\n");
}

TEST(ProgressPrinterTest, NothingReportedPrintsNothing) { EXPECT_EQ(Printed([](ProgressPrinter&) {}), ""); }

}  // namespace
}  // namespace symscan::cli
