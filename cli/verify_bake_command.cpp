// cagebake verify BAKE.vdb [--model MODEL] [--against GOLDEN] [--json [REPORT]] [--report DIR]:
// numerical checks of a harmonic bake (docs/verify.md).
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <sstream>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/bake_samples_compare.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/verify/bake_report.h"
#include "cagebake/bake/control_handles.h"
#include "verify_bake.h"
#include "verify_levels.h"

namespace cagebake::cli {
namespace {

std::string withoutTrailingSlashes(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return dir;
}

// The report directory must exist and be writable, or be creatable (its parent exists and is
// writable); checked before any work.
void checkReportDirectory(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw Error(ExitCode::CannotCreate, dir, "cannot write the report: not a directory");
    if (access(dir.c_str(), W_OK | X_OK) != 0)
      throw Error(ExitCode::CannotCreate, dir, "cannot write the report: the directory is not writable");
    return;
  }
  checkOutputWritable(dir);
}

std::vector<std::size_t> parseVertexList(const std::string& text, std::size_t vertexCount) {
  std::vector<std::size_t> out;
  std::stringstream in(text);
  std::string item;
  const auto badList = [&] {
    return Error(ExitCode::Usage, "--report-vertices", "'" + text + "' is not a list of cage vertex indices (example: 0,5,9)");
  };
  while (std::getline(in, item, ',')) {
    if (item.empty() || item.size() > 12 || !std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw badList();
    const std::size_t v = std::stoull(item);
    if (v >= vertexCount)
      throw Error(ExitCode::Usage, "--report-vertices",
                  "cage vertex " + item + " does not exist (the bake's cage has " + std::to_string(vertexCount) + " vertices)");
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  }
  if (out.empty() || text.back() == ',') throw badList();
  return out;
}

nlohmann::json checkJson(const BakeCheck& c) {
  return {{"key", c.key},           {"name", c.name},     {"quantity", c.quantity},
          {"value", c.value},       {"threshold", c.threshold},
          {"bound", c.lowerBound ? "min" : "max"},       {"where", c.where}, {"passed", c.passed}};
}

nlohmann::json sampleJson(const BakeGridTable& t, std::int64_t sample) {
  if (sample < 0) return nullptr;
  const auto c = t.coordinates(sample);
  return {c[0], c[1], c[2]};
}

}  // namespace

void addVerifyBakeOptions(CLI::App& sub, VerifyBakeOptions& o) {
  BakeThresholds& t = o.thresholds;
  o.minWeight = sub.add_option("--min-weight", t.minWeight, "Bake: smallest allowed w_i at interior samples")
                     ->check(finiteNumber())
                     ->capture_default_str();
  o.maxWeight = sub.add_option("--max-weight", t.maxWeight, "Bake: largest allowed w_i at interior samples (default 1 + 1e-7)")
                     ->check(finiteNumber());
  o.maxResidual = sub.add_option("--max-residual", t.maxResidual,
                                 "Bake: largest allowed solver residual (default: the file's residual_target)")
                       ->check(finiteNumber(0.0));
  o.maxBandUnityError = sub.add_option("--max-band-unity-error", t.maxBandUnityError,
                                       "Bake: largest allowed |sum w - 1| at exterior-band samples")
                              ->check(finiteNumber(0.0))
                              ->capture_default_str();
  o.maxBandLinearError = sub.add_option("--max-band-linear-error", t.maxBandLinearError,
                                        "Bake: largest allowed |sum w v - x| / diagonal at exterior-band samples")
                               ->check(finiteNumber(0.0))
                               ->capture_default_str();
  o.maxInterfaceJump = sub.add_option("--max-interface-jump", t.maxInterfaceJump,
                                      "Bake, adaptive: largest allowed jump of the weights across a level interface")
                             ->check(finiteNumber(0.0))
                             ->capture_default_str();
  o.maxBarycentricError = sub.add_option("--max-barycentric-error", t.maxBarycentricError,
                                         "Bake of a tetrahedron: largest allowed |w_i - barycentric lambda_i|")
                                ->check(finiteNumber(0.0))
                                ->capture_default_str();
  o.modelOption = sub.add_option("--model", o.model, "Bake: also check the bake at this model's points (mesh or .xyz)");
  o.maxOutsideFraction = sub.add_option("--max-outside-fraction", t.maxOutsideFraction,
                                        "Bake, with --model: largest allowed fraction of model points outside the cage")
                             ->check(finiteNumber(0.0))
                             ->check(CLI::Range(0.0, 1.0))
                             ->capture_default_str();
  o.againstOption = sub.add_option("--against", o.against, "Bake: compare with GOLDEN, another bake of the same cage");
  o.maxWeightDifference = sub.add_option("--max-weight-difference", t.maxWeightDifference,
                                         "Bake, with --against: largest allowed |w_i - golden w_i|")
                                ->check(finiteNumber(0.0))
                                ->capture_default_str();
  o.maxRmsWeightDifference = sub.add_option("--max-rms-weight-difference", t.maxRmsWeightDifference,
                                            "Bake, with --against: largest allowed RMS weight difference")
                                   ->check(finiteNumber(0.0))
                                   ->capture_default_str();
  o.maxDeformationDifference =
      sub.add_option("--max-deformation-difference", t.maxDeformationDifference,
                     "Bake, with --against: largest allowed deformation difference, relative to the cage diagonal")
          ->check(finiteNumber(0.0))
          ->capture_default_str();
  o.reportOption = sub.add_option("--report", o.reportDir, "Bake: write an HTML report, DIR/index.html with its pictures");
  o.reportVerticesOption = sub.add_option("--report-vertices", o.reportVertices,
                                          "Bake, with --report: cage vertices to draw, e.g. 0,5,9 (default: the 4 with the "
                                          "largest support)");
  if (CLI::Option* flag = sub.get_option_no_throw("--json")) sub.remove_option(flag);
  o.jsonOption = sub.add_option("--json", o.jsonReport,
                                "Print a machine-readable summary on stdout at the end, or write it to REPORT")
                     ->expected(0, 1);
}

void resolveVerifyArguments(std::string& file, CommonOptions& common, VerifyBakeOptions& o) {
  if (o.jsonOption && o.jsonOption->count() > 0) {
    std::string value = o.jsonReport;
    if (file.empty() && !value.empty()) {  // `verify --json FILE`: the value was the file
      file = value;
      value.clear();
    }
    common.json = value.empty() || value == "-";
    o.jsonReport = common.json ? std::string() : value;
  } else {
    o.jsonReport.clear();
  }
  if (file.empty()) throw CLI::RequiredError("file");
}

void rejectBakeOnlyOptions(const std::string& file, const VerifyBakeOptions& o) {
  for (CLI::Option* opt : {o.modelOption, o.againstOption, o.reportOption, o.reportVerticesOption, o.minWeight, o.maxWeight,
                           o.maxResidual, o.maxBandUnityError, o.maxBandLinearError, o.maxInterfaceJump, o.maxBarycentricError, o.maxOutsideFraction,
                           o.maxWeightDifference, o.maxRmsWeightDifference,
                           o.maxDeformationDifference})
    if (opt && opt->count() > 0)
      throw Error(ExitCode::Usage, opt->get_name(), "applies to harmonic bakes (.vdb) only; " + file + " is a weights file");
}

bool isBakePath(const std::string& file) { return hasExtension(file, "vdb") || startsWithOpenVdbMagic(file); }

void emitVerifyJson(const CommonOptions& common, const VerifyBakeOptions& o, const nlohmann::json& document) {
  if (o.jsonReport.empty()) {
    printJson(common, document);
    return;
  }
  writeFileAtomically(o.jsonReport, document.dump(2) + "\n", "cannot write the JSON report");
}

// The table section (docs/formats.md "Table section") against the weight grids, bit for bit:
// bind reads the section, so one that disagrees with the grids (even freshly sealed) fails.
// `grids`: the table the grids give, built from the rows verify decoded (BakeGridTable::gridSamples).
static BakeCheck tableSectionCheck(const HarmonicBakeFile& section, const BakeSamples& grids) {
  const BakeSamplesDifference d = compareBakeSamples(section.samples(), grids);
  BakeCheck c;
  c.key = "table_section";
  c.name = "table section";
  c.quantity = "entries differing from the weight grids";
  c.value = double(d.differingWeights + d.differingOther);
  c.threshold = 0.0;
  c.where = d.first.empty() ? "" : "(" + d.first + ")";
  c.passed = d.same();
  return c;
}

namespace {

// What runVerifyBake measured, for the report's figures and the JSON document.
struct VerifyFigures {
  const BakeGridTable& table;
  const Cage& cage;
  const BakeThresholds& th;
  const SampleFigures& samples;
  const ResidualFigures& residuals;
  const std::optional<InterfaceFigures>& interfaces;  // version 2
  const std::optional<RuntimeProbeFigures>& probes;   // version 2
  const std::optional<ModelFigures>& model;           // --model
  const std::optional<GoldenFigures>& golden;         // --against
};

// The report's table of figures (--report DIR), in its order.
void addReportFigures(const VerifyFigures& f, BakeReportInput& in) {
  const BakeMetadata& m = f.table.metadata;
  const BakeGridLayout& L = m.layout;
  const auto add = [&in](const std::string& k, const std::string& v) { in.figures.emplace_back(k, v); };
  add("cage vertices / triangles", std::to_string(m.cageVertices.size()) + " / " + std::to_string(m.cageTriangles.size()));
  add("cage fingerprint", m.cageFingerprint);
  add("cage bounding-box diagonal", scientific(f.cage.diagonal));
  add("baked by", "cagebake " + m.toolVersion);
  add("resolution, voxel size", std::to_string(L.resolution) + ", " + scientific(L.voxelSize));
  add("samples (dims)", std::to_string(L.dims[0]) + " x " + std::to_string(L.dims[1]) + " x " + std::to_string(L.dims[2]));
  add("interior samples / valued samples", std::to_string(f.samples.interiorSamples) + " / " + std::to_string(f.samples.valuedSamples));
  if (!f.table.coarse.empty()) {
    add("format version, levels", std::to_string(m.formatVersion) + ", " + std::to_string(f.table.levels()));
    for (const LevelSampleFigures& l : f.samples.levels)
      add("level " + std::to_string(l.level) + " (voxel " + scientific(std::ldexp(L.voxelSize, l.level)) +
              "): stored / interior samples, max |sum w - 1|, min w, max |sum w v - x| / diagonal",
          std::to_string(l.storedSamples) + " / " + std::to_string(l.interiorSamples) + ", " + scientific(l.maxUnityError) +
              ", " + scientific(l.minWeight) + ", " + scientific(l.maxLinearError));
    add("level interfaces: nodes compared (coincident / hanging), max jump",
        std::to_string(f.interfaces->comparedNodes) + " (" + std::to_string(f.interfaces->coincidentNodes) + " / " +
            std::to_string(f.interfaces->hangingNodes) + "), " + scientific(f.interfaces->maxJump));
    add("runtime probes: interface pairs (across levels), max jump",
        std::to_string(f.probes->pairs) + " (" + std::to_string(f.probes->pairsAcrossLevels) + "), " + scientific(f.probes->maxJump));
    add("runtime probes: points bound, max |sum w - 1|, max linear error, min w; raw (deep points) max |sum w - 1|, linear",
        std::to_string(f.probes->points.size()) + ", " + scientific(f.probes->bound.maxUnityError) + ", " +
            scientific(f.probes->bound.maxLinearError) + ", " + scientific(f.probes->bound.minWeight) + "; " +
            std::to_string(f.probes->deepPoints) + ": " + scientific(f.probes->rawMaxUnityError) + ", " +
            scientific(f.probes->rawMaxLinearError));
  }
  if (f.samples.tetrahedron) add("tetrahedron: max |w_i - barycentric lambda_i|", scientific(f.samples.maxBarycentricError));
  add("tolerance, residual target", scientific(m.tolerance) + ", " + scientific(m.residualTarget));
  add("max residual, max iterations", scientific(m.maxResidual) + ", " + std::to_string(m.maxIterations));
  add("bake's own max |sum w - 1|, max |sum w v - x| (metadata, double solution)",
      scientific(m.maxUnityError) + ", " + scientific(m.maxLinearError));
  add("stored weights: max |sum w - 1|, min w, max w", scientific(f.samples.maxUnityError) + ", " +
                                                            scientific(f.samples.minWeight) + ", " + scientific(f.samples.maxWeight));
  add("stored weights: max |sum w v - x| / diagonal", scientific(f.samples.maxLinearError));
  add("exterior band (" + std::to_string(f.samples.bandSamples) + " samples): max |sum w - 1|, max |sum w v - x| / diagonal, "
      "min w, max w",
      scientific(f.samples.bandMaxUnityError) + ", " + scientific(f.samples.bandMaxLinearError) + ", " +
          scientific(f.samples.bandMinWeight) + ", " + scientific(f.samples.bandMaxWeight));
  if (f.model)
    add("model " + f.model->file, std::to_string(f.model->points) + " points, " + std::to_string(f.model->outside) +
                                    " outside the cage, " + std::to_string(f.model->withoutData) +
                                    " without bake data; max linear error " + scientific(f.model->maxLinearError));
  if (f.golden)
    add("golden " + f.golden->file,
        std::string(f.golden->sameLayout ? "same layout" : "other layout (trilinear)") + ", " +
            std::to_string(f.golden->commonSamples) + " common interior samples; max |dw| " +
            scientific(f.golden->maxWeightDifference) + ", rms " + scientific(f.golden->rmsWeightDifference) +
            ", max deformation difference " + scientific(f.golden->maxDeformationDifference) + " x diagonal over " +
            std::to_string(f.golden->poses) + " poses");
}

// The --json document (docs/cli.md "verify").
nlohmann::json verifyBakeJson(const VerifyFigures& f, const std::string& file, const std::string& reportDir,
                              const std::vector<BakeCheck>& checks, const std::vector<std::string>& failures) {
  const BakeMetadata& m = f.table.metadata;
  const BakeGridLayout& L = m.layout;
  nlohmann::json j = {{"command", "verify"},
                      {"kind", "bake"},
                      {"file", file},
                      {"cage_vertices", m.cageVertices.size()},
                      {"cage_triangles", m.cageTriangles.size()},
                      {"cage_fingerprint", m.cageFingerprint},
                      {"format_version", m.formatVersion},
                      {"levels", levelFiguresJson(f.samples, f.table)},
                      {"interfaces", f.interfaces ? interfaceJson(*f.interfaces, f.table) : nlohmann::json(nullptr)},
                      {"runtime_probes", f.probes ? runtimeProbeJson(*f.probes) : nlohmann::json(nullptr)},
                      {"tetrahedron_max_barycentric_error",
                       f.samples.tetrahedron ? nlohmann::json(f.samples.maxBarycentricError) : nlohmann::json(nullptr)},
                      {"resolution", L.resolution},
                      {"voxel_size", L.voxelSize},
                      {"dims", {L.dims[0], L.dims[1], L.dims[2]}},
                      {"diagonal", f.cage.diagonal},
                      {"interior_samples", f.samples.interiorSamples},
                      {"valued_samples", f.samples.valuedSamples},
                      {"interior_samples_without_weights", f.table.insideWithoutWeights},
                      {"non_finite", f.samples.nonFinite},
                      {"max_unity_error", f.samples.maxUnityError},
                      {"worst_unity_sample", sampleJson(f.table, f.samples.worstUnitySample)},
                      {"worst_unity_level", f.samples.worstUnityLevel},
                      {"min_weight", f.samples.minWeight},
                      {"max_weight", f.samples.maxWeight},
                      {"max_linear_error_relative", f.samples.maxLinearError},
                      {"worst_linear_sample", sampleJson(f.table, f.samples.worstLinearSample)},
                      {"worst_linear_level", f.samples.worstLinearLevel},
                      {"min_weight_level", f.samples.minWeightLevel},
                      {"band_samples", f.samples.bandSamples},
                      {"band_max_unity_error", f.samples.bandMaxUnityError},
                      {"worst_band_unity_sample", sampleJson(f.table, f.samples.worstBandUnitySample)},
                      {"band_max_linear_error_relative", f.samples.bandMaxLinearError},
                      {"worst_band_linear_sample", sampleJson(f.table, f.samples.worstBandLinearSample)},
                      {"band_samples_read_from_inside", f.samples.bandReadableSamples},
                      {"band_other_max_linear_error_relative", f.samples.bandUnreadMaxLinearError},
                      {"band_min_weight", f.samples.bandMinWeight},
                      {"band_max_weight", f.samples.bandMaxWeight},
                      {"residual_target", f.residuals.residualTarget},
                      {"residual_threshold", f.residuals.threshold},
                      {"max_residual", f.residuals.maxResidual},
                      {"unconverged_vertices", f.residuals.unconverged},
                      {"thresholds",
                       {{"max_unity_error", f.th.maxUnityError},
                        {"min_weight", f.th.minWeight},
                        {"max_weight", f.th.maxWeight},
                        {"max_linear_error", f.th.maxLinearError},
                        {"max_band_unity_error", f.th.maxBandUnityError},
                        {"max_band_linear_error", f.th.maxBandLinearError},
                        {"max_interface_jump", f.th.maxInterfaceJump},
                        {"max_barycentric_error", f.th.maxBarycentricError},
                        {"max_residual", f.residuals.threshold},
                        {"max_outside_fraction", f.th.maxOutsideFraction},
                        {"max_weight_difference", f.th.maxWeightDifference},
                        {"max_rms_weight_difference", f.th.maxRmsWeightDifference},
                        {"max_deformation_difference", f.th.maxDeformationDifference}}},
                      {"checks", nlohmann::json::array()},
                      {"model", nullptr},
                      {"against", nullptr},
                      {"report", reportDir.empty() ? nlohmann::json(nullptr) : nlohmann::json(reportDir + "/index.html")},
                      {"passed", failures.empty()},
                      {"failures", failures}};
  for (const BakeCheck& c : checks) j["checks"].push_back(checkJson(c));
  if (f.model)
    j["model"] = {{"file", f.model->file},
                  {"points", f.model->points},
                  {"points_outside", f.model->outside},
                  {"points_without_data", f.model->withoutData},
                  {"outside_fraction", f.model->outsideFraction},
                  {"max_linear_error_relative", f.model->maxLinearError},
                  {"worst_linear_point", f.model->worstLinearPoint},
                  {"max_raw_unity_error", f.model->maxRawUnityError},
                  {"min_weight", f.model->minWeight},
                  {"min_weight_point", f.model->minWeightPoint},
                  {"max_unity_error", f.model->maxUnityError}};
  if (f.golden)
    j["against"] = {{"file", f.golden->file},
                    {"same_layout", f.golden->sameLayout},
                    {"common_samples", f.golden->commonSamples},
                    {"skipped_samples", f.golden->skippedSamples},
                    {"max_weight_difference", f.golden->maxWeightDifference},
                    {"worst_sample", sampleJson(f.table, f.golden->worstSample)},
                    {"worst_vertex", f.golden->worstVertex},
                    {"rms_weight_difference", f.golden->rmsWeightDifference},
                    {"poses", f.golden->poses},
                    {"max_deformation_difference_relative", f.golden->maxDeformationDifference},
                    {"rms_deformation_difference_relative", f.golden->rmsDeformationDifference}};
  return j;
}

}  // namespace

int runVerifyBake(const std::string& file, const CommonOptions& common, const VerifyBakeOptions& o,
                  std::optional<double> maxUnityError, std::optional<double> maxLinearError) {
  const auto threads = limitThreads(common);
  BakeThresholds th = o.thresholds;
  if (maxUnityError) th.maxUnityError = *maxUnityError;
  if (maxLinearError) th.maxLinearError = *maxLinearError;
  if (o.reportVerticesOption && o.reportVerticesOption->count() > 0 && o.reportDir.empty())
    throw Error(ExitCode::Usage, "--report-vertices", "needs --report DIR");
  if (o.maxOutsideFraction && o.maxOutsideFraction->count() > 0 && o.model.empty())
    throw Error(ExitCode::Usage, "--max-outside-fraction", "needs --model MODEL");
  for (CLI::Option* opt : {o.maxWeightDifference, o.maxRmsWeightDifference, o.maxDeformationDifference})
    if (opt && opt->count() > 0 && o.against.empty()) throw Error(ExitCode::Usage, opt->get_name(), "needs --against GOLDEN");
  const std::string reportDir = withoutTrailingSlashes(o.reportDir);
  std::vector<std::string> inputs = {file};
  if (!o.model.empty()) inputs.push_back(o.model);
  if (!o.against.empty()) inputs.push_back(o.against);
  if (!o.jsonReport.empty()) checkOutputWritable(o.jsonReport, inputs);
  if (!reportDir.empty()) checkReportDirectory(reportDir);

  if (readBakeMetadata(file).partial) return runVerifyPartial(file, common, o);  // docs/farm.md
  BakeGridLoadOptions loadOptions;
  loadOptions.gridSamples = true;  // for the table-section check: the weights decoded once
  const BakeGridTable table = loadBakeGrids(file, loadOptions);
  // Control handles (docs/handles.md): the handle samples' rows hold MVC(s) - MVC(p), so cage
  // weights dip below 0 near handles; the maximum principle bounds them by the rows' smallest entry.
  if (!table.metadata.handlesJson.empty() && !(o.minWeight && o.minWeight->count() > 0))
    th.minWeight = std::min(th.minWeight, decodeControlHandles(table.metadata.handlesJson, table.metadata.cageVertices, file).minValue -
                                              1e-6);
  const Cage cage = cageOfBake(table);
  std::vector<std::size_t> reportVertices;
  if (!reportDir.empty())
    reportVertices = o.reportVertices.empty() ? largestSupportVertices(table, 4) : parseVertexList(o.reportVertices, table.vertexCount);

  const SampleFigures samples = measureSamples(table, cage);
  const ResidualFigures residuals = measureResiduals(table, th.maxResidual);
  std::vector<BakeCheck> checks = sampleChecks(table, samples, th);
  for (BakeCheck& c : residualChecks(residuals)) checks.push_back(std::move(c));
  // The runtime's view (bind, the adaptive probes, the table section): the file opened once.
  std::optional<HarmonicBakeFile> runtimeBake;
  const auto opened = [&]() -> const HarmonicBakeFile& {
    if (!runtimeBake) runtimeBake.emplace(HarmonicBakeFile::open(file));
    return *runtimeBake;
  };
  // A bake with a table section: bind reads the section, every check above reads the grids.
  if (table.metadata.tableVersion > 0) {
    if (table.gridSamples) {
      checks.push_back(tableSectionCheck(opened(), *table.gridSamples));
    } else {  // version 2 (no section is written for it): the grids' table from the runtime's reader
      HarmonicBakeFile::OpenOptions fromGrids;
      fromGrids.ignoreTable = true;
      checks.push_back(tableSectionCheck(opened(), HarmonicBakeFile::open(file, fromGrids).samples()));
    }
  }
  // Version 2: continuity across the level interfaces, stored and as the runtime samples it.
  std::optional<InterfaceFigures> interfaces;
  std::optional<RuntimeProbeFigures> probes;
  if (!table.coarse.empty()) {
    interfaces = measureInterfaces(table);
    for (BakeCheck& c : interfaceChecks(table, *interfaces, th)) checks.push_back(std::move(c));
    probes = measureRuntimeProbes(opened(), table, cage);
    for (BakeCheck& c : runtimeProbeChecks(*probes, th)) checks.push_back(std::move(c));
  }

  std::optional<ModelFigures> model;
  if (!o.model.empty()) {
    const PolygonMesh mesh = readMeshAndWarn(common, o.model);
    // The weights bind gives the points (the same runtime call, every weight kept).
    HarmonicBindOptions bindOptions;
    bindOptions.threshold = 0.0;
    bindOptions.outside = OutsidePolicy::Defer;
    bindOptions.pointsName = o.model;
    const HarmonicBinding bound = bindHarmonicPoints(opened(), mesh.points, bindOptions);
    model = measureModel(table, cage, o.model, mesh.points, BoundRows{&bound.weights, &bound.flags});
    for (BakeCheck& c : modelChecks(*model, th)) checks.push_back(std::move(c));
  }
  std::optional<GoldenFigures> golden;
  if (!o.against.empty()) {
    const BakeMetadata goldenMeta = loadBakeMetadata(o.against);
    if (goldenMeta.cageFingerprint != table.metadata.cageFingerprint)
      throw Error(ExitCode::DataError, o.against,
                  "the golden bake is of another cage (fingerprint " + goldenMeta.cageFingerprint + ", " + file + " has " +
                      table.metadata.cageFingerprint + ")",
                  "compare against a bake of the same rest cage");
    const BakeGridTable goldenTable = loadBakeGrids(o.against);
    golden = compareWithGolden(table, goldenTable, cage);
    for (BakeCheck& c : goldenChecks(table, *golden, th)) checks.push_back(std::move(c));
  }

  const VerifyFigures figures{table, cage, th, samples, residuals, interfaces, probes, model, golden};
  std::vector<std::string> failures;
  for (const BakeCheck& c : checks)
    if (!c.passed) failures.push_back(c.failureText());
  for (const std::string& f : failures) std::cerr << "cagebake: check failed: " << file << ": " << f << "\n";

  std::unique_ptr<CreatedDirectory> reportGuard;  // a report dir this run created, until all is written
  if (!reportDir.empty()) {
    BakeReportInput in;
    in.file = file;
    in.checks = checks;
    in.vertices = reportVertices;
    in.linearErrors = &samples.linearErrors;
    in.linearThreshold = th.maxLinearError;
    in.deadZone = std::abs(th.minWeight);
    in.toolVersion = CAGEBAKE_VERSION;
    addReportFigures(figures, in);
    reportGuard = writeBakeReport(reportDir, table, cage, in);
  }

  const nlohmann::json j = verifyBakeJson(figures, file, reportDir, checks, failures);
  emitVerifyJson(common, o, j);
  if (reportGuard) reportGuard->keep();  // every output written: a created report dir stays
  // After the --json REPORT file: a failed write must not follow a success line.
  say(common, failures.empty() ? "verify: all checks passed for " + file
                               : "verify: " + std::to_string(failures.size()) + " checks failed for " + file);
  if (!reportDir.empty()) say(common, "verify: report written to " + reportDir + "/index.html");
  return failures.empty() ? 0 : static_cast<int>(ExitCode::CheckFailed);
}

}  // namespace cagebake::cli
