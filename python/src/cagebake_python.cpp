// The `cagebake` Python module (pybind11 + numpy; docs/python.md): open a harmonic bake, bind
// points from it, deform, read/write weights and meshes, and the closed-form mean value and
// Green coordinates. Thin: every computation is the C++ library's, GIL released while it runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <tbb/global_control.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cagebake/bake/bake_pipeline.h"
#include "cagebake/bake/closed_form_reach.h"
#include "cagebake/bake/green.h"
#include "cagebake/bake/mean_value.h"
#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/bind/closed_form_bind.h"
#include "cagebake/bind/harmonic_outside.h"
#include "cagebake/grids/byte_size.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/deformer.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "python_bake.h"

namespace py = pybind11;
using namespace cagebake;

namespace {

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Indices = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

std::unique_ptr<tbb::global_control> limitThreads(int threads) {
  if (threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
  if (threads == 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
}

std::vector<Vec3> toPoints(const Doubles& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(std::string(what) + " must have shape (N, 3)");
  std::vector<Vec3> out(std::size_t(a.shape(0)));
  const double* d = a.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return out;
}

py::array_t<double> fromPoints(const std::vector<Vec3>& p) {
  py::array_t<double> out({py::ssize_t(p.size()), py::ssize_t(3)});
  double* d = out.mutable_data();
  for (std::size_t i = 0; i < p.size(); ++i) {
    d[3 * i] = p[i].x;
    d[3 * i + 1] = p[i].y;
    d[3 * i + 2] = p[i].z;
  }
  return out;
}

std::vector<Triangle> toTriangles(const Indices& a, std::size_t vertexCount) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("triangles must have shape (T, 3)");
  std::vector<Triangle> out(std::size_t(a.shape(0)));
  const std::int64_t* d = a.data();
  for (std::size_t t = 0; t < out.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::int64_t v = d[3 * t + std::size_t(k)];
      if (v < 0 || std::uint64_t(v) >= vertexCount) throw py::value_error("triangle " + std::to_string(t) + " references a missing vertex");
      out[t][std::size_t(k)] = std::uint32_t(v);
    }
  return out;
}

py::array_t<std::uint32_t> fromTriangles(const std::vector<Triangle>& t) {
  py::array_t<std::uint32_t> out({py::ssize_t(t.size()), py::ssize_t(3)});
  std::uint32_t* d = out.mutable_data();
  for (std::size_t i = 0; i < t.size(); ++i)
    for (int k = 0; k < 3; ++k) d[3 * i + std::size_t(k)] = t[i][std::size_t(k)];
  return out;
}

template <class T>
py::array_t<T> copyOf(const std::vector<T>& v) {
  py::array_t<T> out(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// Faces: None, or a sequence of index sequences (polygons kept verbatim).
void setFaces(PolygonMesh& mesh, const py::object& faces) {
  mesh.faceOffsets = {0};
  mesh.faceIndices.clear();
  if (faces.is_none()) return;
  for (const py::handle f : faces) {
    std::size_t n = 0;
    for (const py::handle i : f) {
      const long v = py::cast<long>(i);
      if (v < 0 || std::size_t(v) >= mesh.points.size()) throw py::value_error("a face references a missing point");
      mesh.faceIndices.push_back(std::uint32_t(v));
      ++n;
    }
    if (n < 3) throw py::value_error("a face has fewer than 3 vertices");
    mesh.faceOffsets.push_back(std::uint32_t(mesh.faceIndices.size()));
  }
}

py::list facesOf(const PolygonMesh& mesh) {
  py::list out;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    py::array_t<std::uint32_t> face(py::ssize_t(mesh.faceSize(f)));
    std::copy(mesh.faceIndices.begin() + mesh.faceOffsets[f], mesh.faceIndices.begin() + mesh.faceOffsets[f + 1],
              face.mutable_data());
    out.append(face);
  }
  return out;
}

Cage cageOf(const Doubles& vertices, const Indices& triangles) {
  TriangleMesh mesh;
  mesh.points = toPoints(vertices, "cage_vertices");
  mesh.triangles = toTriangles(triangles, mesh.points.size());
  return makeCage(std::move(mesh), "cage");
}

struct Bake {
  HarmonicBakeFile file;
};

struct Weights {
  BoundWeights bound;
  HarmonicBindReport report;  // harmonic binds only
};

py::array_t<double> dense(const SparseRows& rows, std::size_t columns) {
  py::array_t<double> out({py::ssize_t(rows.rows()), py::ssize_t(columns)});
  double* d = out.mutable_data();
  std::fill(d, d + rows.rows() * columns, 0.0);
  for (std::size_t p = 0; p < rows.rows(); ++p)
    for (auto k = rows.offsets[p]; k < rows.offsets[p + 1]; ++k) d[p * columns + rows.columns[k]] = rows.values[k];
  return out;
}

OutsidePolicy parsePolicy(const std::string& outside) {
  if (outside == "nearest") return OutsidePolicy::Nearest;
  if (outside == "error") return OutsidePolicy::Error;
  if (outside == "mvc") return OutsidePolicy::Defer;
  throw py::value_error("outside must be 'nearest', 'error' or 'mvc', got '" + outside + "'");
}

Weights bind(const Bake& bake, const Doubles& points, const py::object& faces, const std::string& outside,
             int maxInfluences, double threshold, int threads, const std::string& influenceChoice) {
  PolygonMesh model;
  model.points = toPoints(points, "points");
  setFaces(model, faces);
  HarmonicBindOptions options;
  options.outside = parsePolicy(outside);
  if (maxInfluences < 0) throw py::value_error("max_influences must be >= 0 (0: all)");
  options.maxInfluences = maxInfluences;
  try {
    options.influenceChoice = influenceChoiceNamed(influenceChoice);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  options.threshold = threshold;
  options.pointsName = "points";
  options.bakeName = bake.file.path();
  Weights w;
  {
    py::gil_scoped_release release;
    const auto limit = limitThreads(threads);
    // The CLI's bind (bind/harmonic_outside.h): outside "mvc" fills the points outside with
    // mean value coordinates of the bake's rest cage.
    w.bound = bindHarmonicWithOutside(bake.file, std::move(model), options, &w.report);
  }
  return w;
}

// bind_mean_value / bind_green: the CLI's `bind CAGE MODEL --method mvc|green`.
Weights bindClosedForm(bool green, const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points,
                       const py::object& faces, const std::string& outside, int threads) {
  const Cage cage = cageOf(cageVertices, cageTriangles);
  PolygonMesh model;
  model.points = toPoints(points, "points");
  setFaces(model, faces);
  ClosedFormBindOptions options;
  if (outside == "error") options.outside = GreenOutside::Error;
  else if (outside != "extend") throw py::value_error("outside must be 'extend' or 'error', got '" + outside + "'");
  Weights w;
  {
    py::gil_scoped_release release;
    const auto limit = limitThreads(threads);
    w.bound = green ? bindGreen(cage, std::move(model), options) : bindMeanValue(cage, std::move(model), options);
  }
  return w;
}

py::array_t<double> deform(const Weights& w, const Doubles& posed, int threads) {
  const std::vector<Vec3> cage = toPoints(posed, "posed");
  if (cage.size() != w.bound.cageVertices.size())
    throw py::value_error("posed cage has " + std::to_string(cage.size()) + " vertices, the rest cage has " +
                          std::to_string(w.bound.cageVertices.size()));
  std::vector<Vec3> out;
  {
    py::gil_scoped_release release;
    const auto limit = limitThreads(threads);
    deformModel(w.bound, cage, out);
  }
  return fromPoints(out);
}

}  // namespace

PYBIND11_MODULE(cagebake, m) {
  m.doc() = "cagebake: cage-based deformation (harmonic bakes, mean value and Green coordinates). See docs/python.md.";
  m.attr("__version__") = CAGEBAKE_VERSION;
  // Pure-Python submodules (cagebake.farm, docs/farm.md) live in a cagebake/ directory on
  // sys.path (python/cagebake in the source tree, beside this module when installed).
  m.attr("__path__") = py::module_::import("pkgutil").attr("extend_path")(py::list(), "cagebake");

  // cagebake::Error -> Python: missing input FileNotFoundError, unwritable output OSError,
  // everything else ValueError; the message is "<file>: <what>".
  // A bake stopped by its progress callback (or Ctrl-C: KeyboardInterrupt) writes nothing.
  py::register_exception<Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      const std::string text = (e.file().empty() ? "" : e.file() + ": ") + e.what();
      if (e.code() == ExitCode::NoInput) PyErr_SetString(PyExc_FileNotFoundError, text.c_str());
      else if (e.code() == ExitCode::CannotCreate) PyErr_SetString(PyExc_OSError, text.c_str());
      else if (e.code() == ExitCode::Resources) PyErr_SetString(PyExc_MemoryError, text.c_str());
      else PyErr_SetString(PyExc_ValueError, text.c_str());
    }
  });

  py::class_<Bake>(m, "Bake", "An opened harmonic bake (.vdb), its grids converted to one flat table.")
      .def_property_readonly("path", [](const Bake& b) { return b.file.path(); })
      .def_property_readonly("vertex_count", [](const Bake& b) { return b.file.vertexCount(); })
      .def_property_readonly("cage_vertices", [](const Bake& b) { return fromPoints(b.file.metadata().cageVertices); })
      .def_property_readonly("cage_triangles", [](const Bake& b) { return fromTriangles(b.file.metadata().cageTriangles); })
      .def_property_readonly("cage_fingerprint", [](const Bake& b) { return b.file.metadata().cageFingerprint; })
      .def_property_readonly("resolution", [](const Bake& b) { return b.file.layout().resolution; })
      .def_property_readonly("voxel_size", [](const Bake& b) { return b.file.layout().voxelSize; })
      .def_property_readonly("origin", [](const Bake& b) {
        const Vec3 o = b.file.layout().origin;
        return py::make_tuple(o.x, o.y, o.z);
      })
      .def_property_readonly("dims", [](const Bake& b) {
        const auto& d = b.file.layout().dims;
        return py::make_tuple(d[0], d[1], d[2]);
      })
      .def_property_readonly("valued_samples", [](const Bake& b) { return b.file.stats().valuedSamples; })
      .def_property_readonly("inside_samples", [](const Bake& b) { return b.file.stats().insideSamples; })
      .def_property_readonly("metadata", [](const Bake& b) {
        const BakeMetadata& m = b.file.metadata();
        py::dict d;
        d["format_version"] = m.formatVersion;
        d["levels"] = m.levels;  // 1 for a version-1 bake
        d["level_samples"] = b.file.stats().levelSamples.empty()
                                 ? std::vector<std::size_t>{b.file.stats().valuedSamples}
                                 : b.file.stats().levelSamples;
        d["tool_version"] = m.toolVersion;
        d["method"] = m.method;
        d["tolerance"] = m.tolerance;
        d["residual_target"] = m.residualTarget;
        d["prune_tolerance"] = m.pruneTolerance;
        python::putSolveFigures(d, m);
        d["solver_stats"] = m.statsJson;
        // docs/handles.md: the cagebake.handles JSON (control vertex indices), None without handles
        d["handles"] = m.handlesJson.empty() ? py::object(py::none()) : py::object(py::str(m.handlesJson));
        return d;
      })
      .def("inside", [](const Bake& b, const Doubles& points) {
        const std::vector<Vec3> x = toPoints(points, "points");
        py::array_t<bool> out(py::ssize_t(x.size()));
        bool* d = out.mutable_data();
        for (std::size_t i = 0; i < x.size(); ++i) d[i] = insideBakeCage(b.file, x[i]);
        return out;
      }, py::arg("points"), "Inside the bake's cage (winding number >= 1/2), per point: bool (N,)")
      .def("signed_distance", [](const Bake& b, const Doubles& points) {
        const std::vector<Vec3> x = toPoints(points, "points");
        py::array_t<double> out(py::ssize_t(x.size()));
        double* d = out.mutable_data();
        for (std::size_t i = 0; i < x.size(); ++i) d[i] = bakeSignedDistance(b.file.samples(), x[i]);
        return out;
      }, py::arg("points"), "Trilinear cage.sdf (world units, negative inside): float64 (N,)")
      .def("sample", [](const Bake& b, const Doubles& points) {
        const std::vector<Vec3> x = toPoints(points, "points");
        const std::size_t V = b.file.vertexCount();
        py::array_t<double> out({py::ssize_t(x.size()), py::ssize_t(V)});
        double* d = out.mutable_data();
        for (std::size_t i = 0; i < x.size(); ++i) sampleBakeWeights(b.file.samples(), x[i], d + i * V);
        return out;
      }, py::arg("points"), "Raw trilinear weights (not normalised, not sparsified): float64 (N, V)")
      .def("__repr__", [](const Bake& b) {
        return "<cagebake.Bake " + b.file.path() + ": " + std::to_string(b.file.vertexCount()) + " cage vertices, resolution " +
               std::to_string(b.file.layout().resolution) + ">";
      });

  py::class_<Weights>(m, "Weights", "A bound model: sparse weights plus everything deform needs.")
      .def_property_readonly("method", [](const Weights& w) { return methodName(w.bound.method); })
      .def_property_readonly("points", [](const Weights& w) { return fromPoints(w.bound.model.points); })
      .def_property_readonly("faces", [](const Weights& w) { return facesOf(w.bound.model); })
      .def_property_readonly("cage_vertices", [](const Weights& w) { return fromPoints(w.bound.cageVertices); })
      .def_property_readonly("cage_triangles", [](const Weights& w) { return fromTriangles(w.bound.cageTriangles); })
      .def_property_readonly("cage_fingerprint", [](const Weights& w) { return w.bound.cageFingerprint; })
      .def_property_readonly("offsets", [](const Weights& w) { return copyOf(w.bound.vertexWeights.offsets); })
      .def_property_readonly("columns", [](const Weights& w) { return copyOf(w.bound.vertexWeights.columns); })
      .def_property_readonly("values", [](const Weights& w) { return copyOf(w.bound.vertexWeights.values); })
      .def_property_readonly("flags", [](const Weights& w) { return copyOf(w.bound.pointFlags); })
      .def_property_readonly("outside", [](const Weights& w) {
        std::vector<std::uint32_t> out;
        for (std::size_t p = 0; p < w.bound.pointFlags.size(); ++p)
          if (w.bound.pointFlags[p] & kPointExtended) out.push_back(std::uint32_t(p));
        return copyOf(out);
      }, "Indices of the points outside the cage (flag 'extended')")
      .def_property_readonly("nonzeros", [](const Weights& w) { return w.bound.vertexWeights.nonZeros(); })
      .def("dense", [](const Weights& w) { return dense(w.bound.vertexWeights, w.bound.cageVertices.size()); },
           "(P, V) vertex weights")
      .def("dense_face_weights", [](const Weights& w) { return dense(w.bound.faceWeights, w.bound.cageTriangles.size()); },
           "(P, T) face weights (Green only; zeros otherwise)")
      .def("checks", [](const Weights& w) {
        const WeightChecks c = checkWeights(w.bound);
        py::dict d;
        d["max_unity_error"] = c.maxUnityError;
        d["max_linear_error_relative"] = c.maxLinearError;
        d["max_linear_error_inside_relative"] = c.maxLinearErrorUnextended;
        d["min_weight"] = c.minWeight;
        d["max_weight"] = c.maxWeight;
        return d;
      }, "Partition of unity and linear precision at the rest points (as 'cagebake verify')")
      .def("save", [](const Weights& w, const std::string& path) {
        if (isCsvPath(path)) writeWeightsCsv(path, w.bound);
        else writeWeightsFile(path, w.bound);
      }, py::arg("path"), "Writes the binary weights file (docs/formats.md), or the CSV export for a .csv name")
      .def("__len__", [](const Weights& w) { return w.bound.model.points.size(); })
      .def("__repr__", [](const Weights& w) {
        return "<cagebake.Weights " + std::string(methodName(w.bound.method)) + ": " + std::to_string(w.bound.model.points.size()) +
               " points, " + std::to_string(w.bound.vertexWeights.nonZeros()) + " weights>";
      });

  m.def("open_bake", [](const std::string& path) {
    py::gil_scoped_release release;
    return Bake{HarmonicBakeFile::open(path)};
  }, py::arg("path"), "Opens a harmonic bake (.vdb) written by 'cagebake bake'.");

  m.def("bind", &bind, py::arg("bake"), py::arg("points"), py::arg("faces") = py::none(), py::arg("outside") = "nearest",
        py::arg("max_influences") = 0, py::arg("threshold") = HarmonicBindOptions::kDefaultThreshold, py::arg("threads") = 0,
        py::arg("influence_choice") = "auto",
        "Harmonic weights at each point (N, 3) sampled from the bake; no solve. outside: 'nearest' (weights of the "
        "nearest inside sample), 'mvc' (mean value coordinates) or 'error' (ValueError naming the first point). "
        "max_influences: keep at most K per point (0: all), chosen by influence_choice: 'auto' (fit where the cage has "
        ">= 4K vertices, else largest), 'fit' (the K largest refitted) or 'largest' (renormalised); influence_limit.h. faces: optional polygons, kept for save().");

  m.def("deform", &deform, py::arg("weights"), py::arg("posed"), py::arg("threads") = 0,
        "Deformed points (P, 3) for a posed cage (V, 3): x + sum_i w_i (c'_i - c_i) (harmonic, mean value), Green's "
        "formula for Green weights.");

  m.def("read_weights", [](const std::string& path) { return Weights{readWeightsFile(path), {}}; }, py::arg("path"),
        "Reads a binary weights file (any method).");

  m.def("mean_value", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points, int threads) {
    const Cage cage = cageOf(cageVertices, cageTriangles);
    const std::vector<Vec3> x = toPoints(points, "points");
    requireWithinReach(cage, x, "points", "mean value coordinates", kMeanValueReach);
    std::vector<double> lambda;
    {
      py::gil_scoped_release release;
      const auto limit = limitThreads(threads);
      lambda = MeanValueCoordinates(cage).evaluate(x);
    }
    py::array_t<double> out({py::ssize_t(x.size()), py::ssize_t(cage.vertexCount())});
    std::copy(lambda.begin(), lambda.end(), out.mutable_data());
    return out;
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"), py::arg("threads") = 0,
        "Mean value coordinates (P, V) of the points for a closed triangle cage (validated as by 'cagebake bind').");

  // Positive mean value coordinates (bake/positive_mean_value.h): (lambda (P, V), inside (P,) bool,
  // error_bound (P,)); the bind below writes them as a weights file.
  m.def("positive_mean_value", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points,
                                  long long samples, int threads) {
    const Cage cage = cageOf(cageVertices, cageTriangles);
    const std::vector<Vec3> x = toPoints(points, "points");
    requireWithinReach(cage, x, "points", "positive mean value coordinates", kMeanValueReach);
    if (samples < PositiveMeanValueCoordinates::kMinSamples || samples > PositiveMeanValueCoordinates::kMaxSamples)
      throw py::value_error("samples must be in [" + std::to_string(PositiveMeanValueCoordinates::kMinSamples) + ", " +
                            std::to_string(PositiveMeanValueCoordinates::kMaxSamples) + "], got " + std::to_string(samples));
    const std::size_t nv = cage.vertexCount();
    py::array_t<double> lambda({py::ssize_t(x.size()), py::ssize_t(nv)});
    py::array_t<bool> inside(py::ssize_t(x.size()));
    py::array_t<double> bound(py::ssize_t(x.size()));
    {
      double* l = lambda.mutable_data();
      bool* in = inside.mutable_data();
      double* b = bound.mutable_data();
      py::gil_scoped_release release;
      const auto limit = limitThreads(threads);
      const PositiveMeanValueCoordinates pmvc(cage, std::uint32_t(samples));
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, x.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
        PositiveMeanValueCoordinates::Workspace ws(cage);
        PositiveMeanValueCoordinates::PointReport report;
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
          pmvc.evaluate(x[p], l + p * nv, ws, &report);
          in[p] = report.inside;
          b[p] = report.errorBound;
        }
      });
    }
    return py::make_tuple(lambda, inside, bound);
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"),
        py::arg("samples") = PositiveMeanValueCoordinates::kDefaultSamples, py::arg("threads") = 0,
        "Positive mean value coordinates (Lipman et al. 2007): (lambda (P, V) >= 0 with rows summing to 1, inside (P,) "
        "bool, error_bound (P,): a bound on each row's L1 error from the sphere resolution `samples`). Points outside "
        "get the integral over the faces seen from outside.");

  m.def("bind_positive_mean_value", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points,
                                       const py::object& faces, long long samples, int threads) {
    const Cage cage = cageOf(cageVertices, cageTriangles);
    PolygonMesh model;
    model.points = toPoints(points, "points");
    setFaces(model, faces);
    if (samples < PositiveMeanValueCoordinates::kMinSamples || samples > PositiveMeanValueCoordinates::kMaxSamples)
      throw py::value_error("samples must be in [" + std::to_string(PositiveMeanValueCoordinates::kMinSamples) + ", " +
                            std::to_string(PositiveMeanValueCoordinates::kMaxSamples) + "], got " + std::to_string(samples));
    Weights w;
    {
      py::gil_scoped_release release;
      const auto limit = limitThreads(threads);
      w.bound = bindPositiveMeanValue(cage, std::move(model), std::uint32_t(samples));
    }
    return w;
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"), py::arg("faces") = py::none(),
        py::arg("samples") = PositiveMeanValueCoordinates::kDefaultSamples, py::arg("threads") = 0,
        "Weights (method 'pmvc') as 'cagebake bind CAGE MODEL --method pmvc --pmvc-samples SAMPLES'.");

  m.def("green", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points, int threads) {
    const Cage cage = cageOf(cageVertices, cageTriangles);
    const std::vector<Vec3> x = toPoints(points, "points");
    requireWithinReach(cage, x, "points", "Green coordinates", kGreenReach);
    GreenCoordinates::Result r;
    {
      py::gil_scoped_release release;
      const auto limit = limitThreads(threads);
      r = GreenCoordinates(cage).evaluate(x);
    }
    py::array_t<double> omega({py::ssize_t(x.size()), py::ssize_t(cage.vertexCount())});
    py::array_t<double> psi({py::ssize_t(x.size()), py::ssize_t(cage.triangleCount())});
    py::array_t<bool> outside(py::ssize_t(x.size()));
    std::copy(r.omega.begin(), r.omega.end(), omega.mutable_data());
    std::copy(r.psi.begin(), r.psi.end(), psi.mutable_data());
    for (std::size_t p = 0; p < x.size(); ++p) outside.mutable_data()[p] = r.kinds[p] == PointKind::Outside;
    return py::make_tuple(omega, psi, outside);
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"), py::arg("threads") = 0,
        "Green coordinates: (omega (P, V), psi (P, T), outside (P,) bool); outside points get Lipman's exterior "
        "extension. Reproduction: omega @ V + psi @ unit_normals = points.");

  m.def("bind_mean_value", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points,
                              const py::object& faces, int threads) {
    return bindClosedForm(false, cageVertices, cageTriangles, points, faces, "extend", threads);
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"), py::arg("faces") = py::none(),
        py::arg("threads") = 0,
        "Weights (method 'mvc') of the points for a closed triangle cage, as 'cagebake bind CAGE MODEL --method mvc'.");

  m.def("bind_green", [](const Doubles& cageVertices, const Indices& cageTriangles, const Doubles& points,
                         const py::object& faces, const std::string& outside, int threads) {
    return bindClosedForm(true, cageVertices, cageTriangles, points, faces, outside, threads);
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("points"), py::arg("faces") = py::none(),
        py::arg("outside") = "extend", py::arg("threads") = 0,
        "Weights (method 'green', face weights too) as 'cagebake bind CAGE MODEL --method green'; outside: 'extend' "
        "(Lipman's exterior extension, flagged) or 'error' (ValueError naming the first point outside).");

  // cagebake.bake(cage_vertices, cage_triangles, path, ...) and cagebake.bake(cage_path, path, ...).
  auto bakeOptions = [](int resolution, double tolerance, int maxIterations, double prune, const py::object& maxMemory,
                        bool allowInexact, bool edgeRefinement) {
    HarmonicFileOptions o;
    o.resolution = resolution;
    o.tolerance = tolerance;
    o.maxIterations = maxIterations;
    o.prune = prune;
    o.allowInexact = allowInexact;
    o.edgeRefinement = edgeRefinement;
    o.toolVersion = CAGEBAKE_VERSION;
    if (py::isinstance<py::str>(maxMemory)) o.maxMemoryBytes = parseBytes(maxMemory.cast<std::string>(), "max_memory");
    else if (!maxMemory.is_none()) {
      const long long bytes = maxMemory.cast<long long>();
      if (bytes < 1) throw py::value_error("max_memory must be a positive number of bytes or a size such as '2G'");
      o.maxMemoryBytes = std::uint64_t(bytes);
    }
    return o;
  };
  const char* bakeDoc =
      "Bakes harmonic coordinates and writes the .vdb at path, as 'cagebake bake' (the same options, checks, errors "
      "and bytes). progress(solved, total) is called between blocks; returning False cancels (cagebake.Cancelled, "
      "nothing written). levels >= 2 (the default, as the CLI's) bakes adaptively (a version-2 file, as 'cagebake "
      "bake --levels', with the CLI's layout defaults; a cage its finest level nearly covers is baked uniformly, as the "
      "CLI does); levels=1 is the uniform bake (version 1). band: fine voxels around the cage, as --band; "
      "grading=False as --no-grading; edge_grade and level_growth as --edge-grade and --level-growth. controls: a handle file (JSON points and polylines "
      "inside the cage, as --controls, docs/handles.md): each handle vertex gets a weight grid after the cage's. "
      "Returns a summary dict.";
  m.def("bake", [bakeOptions](const std::string& cagePath, const std::string& path, int resolution, double tolerance,
                              int maxIterations, double prune, const py::object& maxMemory, bool allowInexact,
                              bool edgeRefinement, int threads, const py::object& progress, int levels, int band, bool grading,
                              const std::string& controls, double edgeGrade, double levelGrowth) {
    HarmonicFileOptions o = bakeOptions(resolution, tolerance, maxIterations, prune, maxMemory, allowInexact, edgeRefinement);
    checkHarmonicFileOptions(path, o);
    const AdaptiveBakeOptions adaptive = python::adaptiveOptions(levels, band, grading, edgeRefinement, edgeGrade, levelGrowth);
    o.controls = controls;  // docs/handles.md, as --controls
    checkOutputWritable(path, {cagePath});
    std::optional<Cage> cage;
    MeshReadReport report;  // the reader's warnings (skipped OBJ statements), as the CLI's
    {
      py::gil_scoped_release release;
      cage = loadCage(cagePath, &report);
    }
    std::vector<std::string> warnings = report.warnings;
    for (const std::string& w : cageWarnings(*cage)) warnings.push_back(w);
    return python::bakeToFile(*cage, cagePath, std::move(warnings), path, std::move(o), progress, threads, adaptive);
  }, py::arg("cage"), py::arg("path"), py::arg("resolution") = kDefaultResolution, py::arg("tolerance") = 1e-6,
        py::arg("max_iterations") = 200, py::arg("prune") = 1e-9, py::arg("max_memory") = py::none(),
        py::arg("allow_inexact") = false, py::arg("edge_refinement") = true, py::arg("threads") = 0,
        py::arg("progress") = py::none(), py::arg("levels") = AdaptiveBakeOptions{}.levels, py::arg("band") = AdaptiveBakeOptions{}.bandWidth,
        py::arg("grading") = true, py::arg("controls") = "",
        py::arg("edge_grade") = AdaptiveBakeOptions{}.edgeGradeVoxels,
        py::arg("level_growth") = AdaptiveBakeOptions{}.levelGrowth, bakeDoc);
  m.def("bake", [bakeOptions](const Doubles& cageVertices, const Indices& cageTriangles, const std::string& path,
                              int resolution, double tolerance, int maxIterations, double prune, const py::object& maxMemory,
                              bool allowInexact, bool edgeRefinement, int threads, const py::object& progress, int levels,
                              int band, bool grading, const std::string& controls, double edgeGrade,
                              double levelGrowth) {
    HarmonicFileOptions o = bakeOptions(resolution, tolerance, maxIterations, prune, maxMemory, allowInexact, edgeRefinement);
    checkHarmonicFileOptions(path, o);
    const AdaptiveBakeOptions adaptive = python::adaptiveOptions(levels, band, grading, edgeRefinement, edgeGrade, levelGrowth);
    o.controls = controls;  // docs/handles.md, as --controls
    const Cage cage = cageOf(cageVertices, cageTriangles);
    return python::bakeToFile(cage, "cage", cageWarnings(cage), path, std::move(o), progress, threads, adaptive);
  }, py::arg("cage_vertices"), py::arg("cage_triangles"), py::arg("path"), py::arg("resolution") = kDefaultResolution,
        py::arg("tolerance") = 1e-6, py::arg("max_iterations") = 200, py::arg("prune") = 1e-9,
        py::arg("max_memory") = py::none(), py::arg("allow_inexact") = false, py::arg("edge_refinement") = true,
        py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("levels") = AdaptiveBakeOptions{}.levels,
        py::arg("band") = AdaptiveBakeOptions{}.bandWidth, py::arg("grading") = true, py::arg("controls") = "",
        py::arg("edge_grade") = AdaptiveBakeOptions{}.edgeGradeVoxels,
        py::arg("level_growth") = AdaptiveBakeOptions{}.levelGrowth, bakeDoc);

  m.def("load_mesh", [](const std::string& path) {
    MeshReadReport report;
    const PolygonMesh mesh = readMesh(path, &report);
    // What the read skipped (an OBJ's statements cagebake does not use) as a Python
    // UserWarning, "<file>: skipped N statements ..." (an error where warnings are errors).
    for (const std::string& w : report.warnings)
      if (PyErr_WarnEx(PyExc_UserWarning, (path + ": " + w).c_str(), 1) != 0) throw py::error_already_set();
    return py::make_tuple(fromPoints(mesh.points), facesOf(mesh));
  }, py::arg("path"),
        "Reads a mesh or point list: (points (N, 3), faces as a list of index arrays). Statements of an OBJ that "
        "cagebake does not use are skipped with one UserWarning.");

  m.def("save_mesh", [](const std::string& path, const Doubles& points, const py::object& faces) {
    PolygonMesh mesh;
    mesh.points = toPoints(points, "points");
    setFaces(mesh, faces);
    writeMesh(path, mesh);
  }, py::arg("path"), py::arg("points"), py::arg("faces") = py::none(), "Writes a mesh or point list (atomic).");
}
