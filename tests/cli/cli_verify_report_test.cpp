// `cagebake verify BAKE.vdb --report DIR` (docs/verify.md, "Report"): DIR/index.html with the
// checks table, the figures and PNG pictures next to it, self-contained; and the page as
// headless Chromium renders it (skipped when Debian's `chromium` is not installed).

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "cli_verify_bake_fixture.h"

namespace cagebake_cli_test {
namespace {

// The <img src="..."> of a page, in order.
std::vector<std::string> imageSources(const std::string& html) {
  std::vector<std::string> out;
  const std::string open = "<img src=\"";
  for (std::size_t at = html.find(open); at != std::string::npos; at = html.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = html.find('"', begin);
    if (end == std::string::npos) break;
    out.push_back(html.substr(begin, end - begin));
  }
  return out;
}

bool isPng(const std::string& bytes) { return bytes.size() > 24 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0; }
// Width and height from a PNG's IHDR.
std::pair<unsigned, unsigned> pngSize(const std::string& bytes) {
  const auto be32 = [&](std::size_t at) {
    return (unsigned(std::uint8_t(bytes[at])) << 24) | (unsigned(std::uint8_t(bytes[at + 1])) << 16) |
           (unsigned(std::uint8_t(bytes[at + 2])) << 8) | unsigned(std::uint8_t(bytes[at + 3]));
  };
  return {be32(16), be32(20)};
}

class CliVerifyReport : public CliVerifyBake {};

TEST_F(CliVerifyReport, WritesIndexWithChecksFiguresAndPictures) {
  const std::string b = bake("lprism", 24, lPrism()), dir = path("report");
  const RunResult r = run({"verify", b, "--report", dir});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("verify: report written to " + dir + "/index.html"), std::string::npos) << r.describe();
  const std::string html = readFile(dir + "/index.html");
  EXPECT_NE(html.find("<table id=\"checks\">"), std::string::npos);
  EXPECT_NE(html.find("<table id=\"figures\">"), std::string::npos);
  for (const char* key : {"finite_weights", "partition_of_unity", "min_weight", "max_weight", "linear_precision",
                          "band_partition_of_unity", "band_linear_precision", "residual", "convergence", "table_section"})
    EXPECT_NE(html.find("<tr class=\"pass\" data-check=\"" + std::string(key) + "\">"), std::string::npos) << key;
  EXPECT_NE(html.find("all 10 checks passed"), std::string::npos);
  // Self-contained: no network, no external style sheet or script.
  for (const char* forbidden : {"http:", "https:", "<link", "<script src", "@import", "url("})
    EXPECT_EQ(html.find(forbidden), std::string::npos) << forbidden;
  // Four slices (the vertices with the largest support), two pictures each, the colour scale
  // and the histogram; every picture a PNG next to index.html.
  const std::vector<std::string> images = imageSources(html);
  EXPECT_EQ(images.size(), 4u * 2 + 2) << html;
  int slices = 0;
  for (const std::string& src : images) {
    EXPECT_EQ(src.find('/'), std::string::npos) << src;
    const std::string bytes = readFile(dir + "/" + src);
    EXPECT_TRUE(isPng(bytes)) << src;
    EXPECT_GT(pngSize(bytes).first, 100u) << src;
    slices += src.rfind("slice_w", 0) == 0;
  }
  EXPECT_EQ(slices, 8);
  EXPECT_NE(html.find("src=\"colorbar.png\""), std::string::npos);
  EXPECT_NE(html.find("src=\"linear_error_histogram.png\""), std::string::npos);
  // Deterministic: a second report is byte for byte the same.
  ASSERT_EQ(run({"verify", b, "--report", path("again"), "--quiet"}).exitCode, 0);
  for (const std::string& src : images) EXPECT_TRUE(readFile(dir + "/" + src) == readFile(path("again/" + src))) << src;
  EXPECT_EQ(readFile(dir + "/index.html"), readFile(path("again/index.html")));
}

// Version 2 (the cube at 40 with 3 levels, explicit --levels): each slice gets a third picture,
// its samples by level; the mid-plane pictures show the levels inside, every level present on
// the middle planes (the cube's core is coarse), and the legend names each level.
TEST_F(CliVerifyReport, AdaptiveReportShowsTheLevels) {
  const std::string b = bake("cube3", 40, unitCube(), kCubeThreeLevels), dir = path("report");
  ASSERT_EQ(run({"verify", b, "--report", dir, "--quiet"}).exitCode, 0);
  const std::string html = readFile(dir + "/index.html");
  const std::vector<std::string> images = imageSources(html);
  EXPECT_EQ(images.size(), 4u * 3 + 3 + 2) << html;
  int levelPictures = 0;
  for (const std::string& src : images) {
    EXPECT_TRUE(isPng(readFile(dir + "/" + src))) << src;
    levelPictures += src.find("_levels.png") != std::string::npos || src.rfind("levels_", 0) == 0;
  }
  EXPECT_EQ(levelPictures, 4 + 3);
  EXPECT_NE(html.find("<p id=\"levels-legend\">Adaptive bake, 3 levels"), std::string::npos) << html;
  for (const char* level : {"level 0 (voxel 0.025)", "level 1 (voxel 0.05)", "level 2 (voxel 0.1)"})
    EXPECT_NE(html.find(level), std::string::npos) << level;
  for (const char* axis : {"x", "y", "z"}) {
    const std::size_t at = html.find("<figure id=\"levels-" + std::string(axis) + "\">");
    ASSERT_NE(at, std::string::npos) << axis;
    const std::size_t counts = html.find("samples per level: ", at), end = html.find('.', counts);
    ASSERT_NE(counts, std::string::npos);
    std::stringstream in(html.substr(counts + 19, end - counts - 19));
    std::string item;
    int levels = 0;
    while (std::getline(in, item, ',')) {
      EXPECT_GT(std::stol(item), 0) << axis << ": " << html.substr(counts, end - counts);
      ++levels;
    }
    EXPECT_EQ(levels, 3) << axis;
  }
}

TEST_F(CliVerifyReport, ReportVerticesChooseTheSlices) {
  const std::string b = bake("cube", 16), dir = path("r");
  const RunResult r = run({"verify", b, "--report", dir + "/", "--report-vertices", "5,0,5"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const std::vector<std::string> images = imageSources(readFile(dir + "/index.html"));
  EXPECT_EQ(images, (std::vector<std::string>{"colorbar.png", "slice_w005_bake.png", "slice_w005_mvc.png",
                                              "slice_w000_bake.png", "slice_w000_mvc.png", "linear_error_histogram.png"}));
}

TEST_F(CliVerifyReport, FailingBakeStillGetsItsReport) {
  const std::string good = bake("cube", 16);
  const std::string bad = defective(good, "scaled.vdb", {BakeDefect::ScaleGrid, 3, 1.05});
  const std::string dir = path("r");
  const RunResult r = run({"verify", bad, "--report", dir, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string html = readFile(dir + "/index.html");
  EXPECT_NE(html.find("<tr class=\"fail\" data-check=\"partition_of_unity\">"), std::string::npos) << html;
  EXPECT_NE(html.find("checks failed"), std::string::npos);
  EXPECT_NE(r.out.find("\"report\": \"" + dir + "/index.html\""), std::string::npos) << r.describe();
}

TEST_F(CliVerifyReport, ReportDirectoryThatCannotBeWrittenIsExit73BeforeAnyWork) {
  const std::string b = bake("cube", 16);
  const std::string file = input("plain.txt", "x\n");
  expectError(run({"verify", b, "--report", file}), 73, "plain.txt", {"not a directory"});
  expectError(run({"verify", b, "--report", path("no/such/dir")}), 73, "dir", {"does not exist"});
}

// Renders DIR/index.html in headless Chromium: a screenshot of the page with its pictures, and
// the DOM after loading with every one of `images` loaded and decoded.
void expectRendered(const std::string& dir, const std::string& profile, const std::string& shot, int images) {
  const std::string url = "file://" + dir + "/index.html";
  const std::string chromium = "timeout 90 chromium --headless --disable-gpu --no-sandbox --no-first-run "
                               "--user-data-dir='" + profile + "' --enable-logging=stderr --v=0 ";
  const auto screenshot = shellOutput(chromium + "--screenshot='" + shot + "' --window-size=1200,1600 '" + url + "'");
  ASSERT_EQ(screenshot.first, 0) << screenshot.second;
  ASSERT_TRUE(fileExists(shot)) << screenshot.second;
  const std::string png = readFile(shot);
  ASSERT_TRUE(isPng(png));
  EXPECT_EQ(pngSize(png), (std::pair<unsigned, unsigned>(1200, 1600)));
  EXPECT_GT(png.size(), 40000u) << "a blank page is about 5 KB; the report with its pictures far more";
  // The DOM after loading: the checks table is there, and the page's own probe found every
  // picture loaded and decoded (data-images="<images> <broken>").
  const auto dom = shellOutput(chromium + "--dump-dom '" + url + "'");
  ASSERT_EQ(dom.first, 0) << dom.second;
  EXPECT_NE(dom.second.find("<table id=\"checks\">"), std::string::npos) << dom.second.substr(0, 3000);
  EXPECT_NE(dom.second.find("data-images=\"" + std::to_string(images) + " 0\""), std::string::npos)
      << dom.second.substr(0, 3000);
  for (const std::string& out : {screenshot.second, dom.second}) {
    EXPECT_EQ(out.find("Uncaught"), std::string::npos) << out;
    EXPECT_EQ(out.find("ERR_FILE_NOT_FOUND"), std::string::npos) << out;
    EXPECT_EQ(out.find("Failed to load resource"), std::string::npos) << out;
  }
}

TEST_F(CliVerifyReport, PageRendersInHeadlessChromium) {
  const auto found = shellOutput("command -v chromium");
  if (found.first != 0) GTEST_SKIP() << "chromium not installed (Debian package chromium; scripts/setup.sh installs it)";
  const std::string b = bake("lprism", 20, lPrism()), dir = path("report");
  ASSERT_EQ(run({"verify", b, "--report", dir, "--quiet"}).exitCode, 0);
  expectRendered(dir, path("chromium-profile"), path("shot.png"), 10);
}

// Version 2: the levels pictures too (4 slices x 3, 3 mid-planes, colour bar, histogram).
TEST_F(CliVerifyReport, AdaptivePageRendersInHeadlessChromium) {
  const auto found = shellOutput("command -v chromium");
  if (found.first != 0) GTEST_SKIP() << "chromium not installed (Debian package chromium; scripts/setup.sh installs it)";
  const std::string a = bake("lprism3", 24, lPrism(), {"--levels", "3", "--uniform-coverage", "2"}), dir2 = path("report2");
  ASSERT_EQ(run({"verify", a, "--report", dir2, "--quiet"}).exitCode, 0);
  expectRendered(dir2, path("chromium-profile2"), path("shot2.png"), 17);
}

}  // namespace
}  // namespace cagebake_cli_test
