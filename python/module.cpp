// The `asperity` Python module (pybind11): scenes, their fields evaluated on numpy arrays,
// Lipschitz bounds, renders as numpy arrays and the exporters. Everything runs on the C++
// library; long work releases the GIL. The same extension serves python3 and Blender (both
// on the system's Python 3.11). Its interface in Python terms: python/asperity.pyi.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "asperity/eval/lipschitz.h"
#include "asperity/eval/points.h"
#include "asperity/eval/summary.h"
#include "asperity/eval/tape.h"
#include "asperity/image/image.h"
#include "asperity/image/pixels.h"
#include "asperity/mesh/dual_contour.h"
#include "asperity/mesh_formats/mesh_writer.h"
#include "asperity/povray/pov_writer.h"
#include "asperity/render/camera.h"
#include "asperity/render/renderer.h"
#include "asperity/scene/scene.h"
#include "asperity/util/files.h"
#include "asperity/vdb/vdb_writer.h"

namespace py = pybind11;
using namespace asperity;

namespace {

using Points = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A field of a loaded scene: the scene stays alive as long as any of its fields.
struct PyField {
  std::shared_ptr<Scene> scene;
  std::string name;
  std::shared_ptr<const Tape> tape;  // for evaluation (registers allocated)

  const Field& field() const { return scene->fields.at(name); }
};

// The leading shape of an array of points (..., 3), checked.
std::vector<py::ssize_t> leading_shape(const Points& a, const char* what) {
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != 3)
    throw py::value_error(std::string(what) + " must be an array of shape (..., 3), got " +
                          std::string(py::str(py::tuple(py::cast(
                              std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))))));
  return {a.shape(), a.shape() + a.ndim() - 1};
}

std::size_t count(const std::vector<py::ssize_t>& shape) {
  std::size_t n = 1;
  for (py::ssize_t s : shape) n *= std::size_t(s);
  return n;
}

Box box_of(py::object lo, py::object hi, const Box& fallback) {
  if (lo.is_none() && hi.is_none()) return fallback;
  if (lo.is_none() || hi.is_none()) throw py::value_error("give both lo and hi, or neither");
  const auto l = lo.cast<std::array<double, 3>>(), h = hi.cast<std::array<double, 3>>();
  const Box b{{l[0], l[1], l[2]}, {h[0], h[1], h[2]}};
  if (!(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z))
    throw py::value_error("the box's lo must not exceed its hi on any axis");
  return b;
}

std::shared_ptr<Scene> load(const std::string& path, const ParamValues& params) {
  py::gil_scoped_release unlocked;
  return std::make_shared<Scene>(load_scene(path, params));
}

std::shared_ptr<Scene> parse(const std::string& text, const std::string& path,
                             const ParamValues& params) {
  py::gil_scoped_release unlocked;
  return std::make_shared<Scene>(parse_scene(text, path, params));
}

PyField field_of(const std::shared_ptr<Scene>& s, const std::string& name) {
  if (!s->fields.count(name)) {
    std::string names;
    for (const std::string& n : s->field_order) names += (names.empty() ? "" : ", ") + n;
    throw py::key_error("no field named '" + name + "' (the scene's fields: " + names + ")");
  }
  return {s, name, std::make_shared<const Tape>(compile(s->fields.at(name)))};
}

std::string surface_name(const Scene& s, const std::optional<std::string>& field) {
  if (field) {
    if (!s.fields.count(*field)) throw py::key_error("no field named '" + *field + "'");
    return *field;
  }
  if (!s.surface) throw py::value_error("the scene has no surface: name a field");
  return s.render.field;
}

// The render's channels as arrays of shape (height, width[, k]).
py::dict image_arrays(const Image& image) {
  const auto plane = [&](std::initializer_list<int> channels) {
    const py::ssize_t k = py::ssize_t(channels.size());
    std::vector<py::ssize_t> shape{image.height, image.width};
    if (k > 1) shape.push_back(k);
    py::array_t<float> a(shape);
    float* out = a.mutable_data();
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const float* px = image.at(x, y);
        for (int c : channels) *out++ = px[c];
      }
    return a;
  };
  // render_channel_names(): R G B A N.X N.Y N.Z Z evals status
  py::dict d;
  d["rgba"] = plane({0, 1, 2, 3});
  d["normal"] = plane({4, 5, 6});
  d["depth"] = plane({7});
  d["evals"] = plane({8});
  d["status"] = plane({9});
  return d;
}

py::dict render_scene(const std::shared_ptr<Scene>& s, const std::optional<std::string>& field,
                      std::optional<std::pair<int, int>> size,
                      const std::optional<std::string>& tracer,
                      const std::optional<std::string>& aov, std::optional<int> spp) {
  const Field& f = s->fields.at(surface_name(*s, field));
  RenderOptions o = render_options(*s, f);
  if (size) {
    if (size->first < 1 || size->second < 1 || size->first > kMaxImageSide ||
        size->second > kMaxImageSide)
      throw py::value_error("size must be (width, height), each from 1 to " +
                            std::to_string(kMaxImageSide));
    o.width = size->first, o.height = size->second;
  }
  try {
    if (tracer) o.tracer.kind = parse_tracer_kind(*tracer);
    if (aov) o.display = parse_mode(*aov, kAllModes, "AOV");
    if (spp) check_spp(*spp), o.spp = *spp;
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  if (o.tracer.kind == TracerKind::Sphere && !std::isfinite(o.tracer.lipschitz))
    throw py::value_error(
        "the field has no finite Lipschitz bound over the scene bounds, so it cannot be sphere "
        "traced: use tracer='segment', 'march' or 'pov'");
  if (o.tracer.kind == TracerKind::Hierarchy && !o.tracer.system)
    throw py::value_error("tracer 'hierarchy' needs a surface ifs_distance(system) [- c]");
  RenderResult r;
  {
    py::gil_scoped_release unlocked;
    r = render(f, s->view(), o);
  }
  py::dict d = image_arrays(r.image);
  d["stats"] =
      py::dict(py::arg("seconds") = r.stats.seconds, py::arg("rays") = r.stats.rays,
               py::arg("hits") = r.stats.hits, py::arg("evaluations") = r.stats.evaluations,
               py::arg("tracer") = std::string(tracer_name(o.tracer.kind)));
  return d;
}

// The Python exception for scene errors: carries file, line, column, message and hint.
PyObject* scene_error_type = nullptr;

}  // namespace

PYBIND11_MODULE(asperity, m) {
  m.doc() =
      "asperity: rough implicit surfaces (Hart 1995).\n\n"
      "Load a scene (asperity.load('scene.toml') or asperity.parse(text)), take a field\n"
      "(scene.field('surface')) and evaluate it on numpy arrays of points of shape (..., 3):\n"
      "values, gradients, intervals over boxes, Lipschitz bounds. scene.render() returns the\n"
      "image as numpy arrays; scene.export_pov/export_vdb/export_mesh write files for\n"
      "POV-Ray, Blender and mesh tools. Scene errors raise asperity.SceneError with the\n"
      "file, line and column.";
  m.attr("__version__") = ASPERITY_VERSION;

  scene_error_type = PyErr_NewExceptionWithDoc(
      "asperity.SceneError",
      "An error in a scene file or in the parameters given for it: .file, .line, .column "
      "(1-based; 0 when the error has no position), .message and .hint.",
      PyExc_ValueError, nullptr);
  m.attr("SceneError") = py::handle(scene_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SceneError& e) {
      py::object error = py::reinterpret_borrow<py::object>(scene_error_type)(e.what());
      error.attr("file") = e.pos().file;
      error.attr("line") = e.pos().line;
      error.attr("column") = e.pos().column;
      error.attr("message") = e.message();
      error.attr("hint") = e.hint();
      PyErr_SetObject(scene_error_type, error.ptr());
    } catch (const OutputPathError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  py::class_<PyField>(m, "Field",
                      "A named field of a scene: f(x, y, z), negative inside the surface.")
      .def_property_readonly("name", [](const PyField& f) { return f.name; })
      .def_property_readonly(
          "nodes", [](const PyField& f) { return f.field().node_count(); },
          "distinct nodes of the field graph")
      .def_property_readonly(
          "tape_length", [](const PyField& f) { return f.tape->code.size(); },
          "instructions of the compiled tape")
      .def(
          "values",
          [](const PyField& f, const Points& points, bool exact) -> py::object {
            const auto shape = leading_shape(points, "points");
            const std::size_t n = count(shape);
            if (exact) {
              py::array_t<double> out(shape);
              double* o = out.mutable_data();
              const double* p = points.data();
              {
                py::gil_scoped_release unlocked;
                exact_values(*f.tape, p, n, o);
              }
              return std::move(out);
            }
            py::array_t<float> out(shape);
            float* o = out.mutable_data();
            const double* p = points.data();
            {
              py::gil_scoped_release unlocked;
              float_values(*f.tape, p, n, o);
            }
            return std::move(out);
          },
          py::arg("points"), py::arg("exact") = true,
          "f at each point of an array of shape (..., 3); the result has shape (...).\n"
          "exact=True: doubles, bit for bit asperity's exact evaluator (and POV-Ray's\n"
          "exported functions); exact=False: float32 from the SIMD batch evaluator, faster,\n"
          "within its float error bound.")
      .def(
          "gradients",
          [](const PyField& f, const Points& points) {
            const auto shape = leading_shape(points, "points");
            std::vector<py::ssize_t> out_shape = shape;
            out_shape.push_back(3);
            py::array_t<double> out(out_shape);
            double* o = out.mutable_data();
            const double* p = points.data();
            {
              py::gil_scoped_release unlocked;
              exact_gradients(*f.tape, p, count(shape), o);
            }
            return out;
          },
          py::arg("points"), "∇f at each point (forward-mode duals): shape (..., 3).")
      .def(
          "intervals",
          [](const PyField& f, const Points& lo, const Points& hi) {
            const auto shape = leading_shape(lo, "lo");
            if (leading_shape(hi, "hi") != shape)
              throw py::value_error("lo and hi must have the same shape");
            std::vector<py::ssize_t> out_shape = shape;
            out_shape.push_back(2);
            py::array_t<double> out(out_shape);
            double* o = out.mutable_data();
            const double *l = lo.data(), *h = hi.data();
            for (std::size_t i = 0; i < count(shape); ++i)
              for (int k = 0; k < 3; ++k)
                if (!(l[3 * i + k] <= h[3 * i + k]))
                  throw py::value_error("box " + std::to_string(i) +
                                        ": lo must not exceed hi on any axis");
            {
              py::gil_scoped_release unlocked;
              box_intervals(*f.tape, l, h, count(shape), o);
            }
            return out;
          },
          py::arg("lo"), py::arg("hi"),
          "An enclosure [min, max] of f over each box (corners lo and hi, shape (..., 3)):\n"
          "shape (..., 2). Interval arithmetic: a proof, often wider than the true range.")
      .def(
          "interval",
          [](const PyField& f, py::object lo, py::object hi) {
            const Box b = box_of(lo, hi, f.scene->bounds);
            const Interval v = PointEvaluator(*f.tape).interval(b);
            return std::pair{v.lo, v.hi};
          },
          py::arg("lo") = py::none(), py::arg("hi") = py::none(),
          "An enclosure (min, max) of f over the box (default: the scene bounds).")
      .def(
          "lipschitz",
          [](const PyField& f, py::object lo, py::object hi) {
            const Box b = box_of(lo, hi, f.scene->bounds);
            py::gil_scoped_release unlocked;
            return lipschitz_bound(f.field(), b);
          },
          py::arg("lo") = py::none(), py::arg("hi") = py::none(),
          "A proved Lipschitz bound of f over the box (default: the scene bounds), from the\n"
          "paper's rules; inf where the rules find none. Not a sampled estimate.")
      .def("__repr__", [](const PyField& f) {
        return "<asperity.Field '" + f.name + "' of " + f.scene->path + ">";
      });

  py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "A loaded scene file.")
      .def_readonly("path", &Scene::path)
      .def_readonly("title", &Scene::title)
      .def_readonly("description", &Scene::description)
      .def_property_readonly(
          "fields", [](const Scene& s) { return s.field_order; }, "the names of its fields")
      .def_property_readonly(
          "surface",
          [](const Scene& s) -> py::object {
            return s.surface ? py::cast(s.render.field) : py::none();
          },
          "the name of the field it renders (render.field), or None")
      .def_property_readonly(
          "params",
          [](const Scene& s) {
            py::dict d;
            for (const SceneParam& p : s.params)
              d[py::str(p.name)] =
                  py::dict(py::arg("value") = p.value, py::arg("file_value") = p.file_value,
                           py::arg("min") = p.min ? py::cast(*p.min) : py::none(),
                           py::arg("max") = p.max ? py::cast(*p.max) : py::none());
            return d;
          },
          "its [params]: name -> {value, file_value, min, max} (None where unbounded)")
      .def_property_readonly(
          "bounds",
          [](const Scene& s) {
            return std::pair{std::array{s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z},
                             std::array{s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z}};
          },
          "((xmin, ymin, zmin), (xmax, ymax, zmax))")
      .def(
          "field",
          [](const std::shared_ptr<Scene>& s, const std::string& name) {
            return field_of(s, name);
          },
          py::arg("name"), "The named field (raises KeyError for a name the scene has not).")
      .def("render", &render_scene, py::arg("field") = py::none(), py::arg("size") = py::none(),
           py::arg("tracer") = py::none(), py::arg("aov") = py::none(), py::arg("spp") = py::none(),
           "Render with asperity's tracer (default: the scene's [render] settings).\n"
           "Returns a dict of float32 arrays: rgba (h, w, 4; the RGB of `aov`, default shaded),\n"
           "normal (h, w, 3), depth (h, w; ray distance, 0 where nothing is hit), evals and\n"
           "status (h, w), and stats (a dict).")
      .def(
          "export_pov",
          [](const std::shared_ptr<Scene>& s, const std::string& path,
             const std::optional<std::string>& field, const std::string& mode,
             std::optional<std::pair<int, int>> size) {
            PovExportOptions o;
            try {
              o.mode = parse_mode(mode, kPovModes);
            } catch (const std::invalid_argument& e) {
              throw py::value_error(e.what());
            }
            o.width = size ? size->first : s->render.width;
            o.height = size ? size->second : s->render.height;
            std::string text;
            {
              py::gil_scoped_release unlocked;
              text = export_pov_scene(*s, surface_name(*s, field), o);
              write_file_atomically(path, text);
            }
            return path;
          },
          py::arg("path"), py::arg("field") = py::none(), py::arg("mode") = "shaded",
          py::arg("size") = py::none(),
          "Write a POV-Ray 3.7 scene whose isosurface functions compute asperity's values.")
      .def(
          "export_vdb",
          [](const std::shared_ptr<Scene>& s, const std::string& path,
             const std::optional<std::string>& field, double voxel) {
            VdbExportOptions o;
            o.voxel_size = voxel;
            o.scene = s->path;
            o.field = surface_name(*s, field);
            try {
              o.medium = scene_medium(*s);
            } catch (const std::invalid_argument&) {
              // no surface and no density: the level set alone
            }
            VdbExportStats st;
            {
              py::gil_scoped_release unlocked;
              st = export_vdb(s->fields.at(o.field), s->bounds, o, path);
            }
            return py::dict(py::arg("active_voxels") = st.active_voxels,
                            py::arg("samples") = st.samples, py::arg("seconds") = st.seconds);
          },
          py::arg("path"), py::arg("field") = py::none(), py::arg("voxel") = 0.01,
          "Write an OpenVDB file: the level set 'surface' and the fog 'density'.")
      .def(
          "export_mesh",
          [](const std::shared_ptr<Scene>& s, const std::string& path,
             const std::optional<std::string>& field, std::optional<double> cell) {
            const Field& f = s->fields.at(surface_name(*s, field));
            MeshOptions o;
            o.cell = cell ? *cell : default_mesh_cell(f, s->bounds);
            MeshExportStats st;
            {
              py::gil_scoped_release unlocked;
              st = export_mesh(f, s->bounds, o, path);
            }
            return py::dict(py::arg("vertices") = st.file.vertices,
                            py::arg("triangles") = st.file.triangles, py::arg("cell") = o.cell,
                            py::arg("seconds") = st.mesher.seconds);
          },
          py::arg("path"), py::arg("field") = py::none(), py::arg("cell") = py::none(),
          "Write the surface as a dual-contouring mesh (.ply, .obj, .stl, .glb or .3mf).")
      .def_property_readonly(
          "camera",
          [](const Scene& s) {
            const Camera& c = s.camera;
            return py::dict(
                py::arg("eye") = std::array{c.eye.x, c.eye.y, c.eye.z},
                py::arg("look_at") = std::array{c.look_at.x, c.look_at.y, c.look_at.z},
                py::arg("up") = std::array{c.up.x, c.up.y, c.up.z},
                py::arg("fov_degrees") = c.fov_degrees, py::arg("orthographic") = c.orthographic,
                py::arg("ortho_width") = c.ortho_width, py::arg("matrix") = camera_to_world(c));
          },
          "eye, look_at, up, fov_degrees (full horizontal), orthographic, ortho_width, and matrix\n"
          "(4x4 camera-to-world, looking along -Z with +Y up). asperity's world is y-up.")
      .def_property_readonly(
          "light",
          [](const Scene& s) {
            const Light& l = s.light;
            return py::dict(
                py::arg("directional") = l.directional,
                py::arg("direction") = std::array{l.direction.x, l.direction.y, l.direction.z},
                py::arg("position") = std::array{l.position.x, l.position.y, l.position.z},
                py::arg("intensity") = l.intensity, py::arg("ambient") = l.ambient,
                py::arg("shadows") = l.shadows);
          },
          "directional, direction (of travel), position, intensity, ambient, shadows")
      .def_property_readonly(
          "color",
          [](const Scene& s) {
            const Vec3 c = s.material.color;
            return std::array{c.x, c.y, c.z};
          },
          "the material's reflectance (r, g, b)")
      .def(
          "mesh",
          [](const std::shared_ptr<Scene>& s, const std::optional<std::string>& field,
             std::optional<double> cell) {
            const Field& f = s->fields.at(surface_name(*s, field));
            MeshOptions o;
            o.cell = cell ? *cell : default_mesh_cell(f, s->bounds);
            if (!(o.cell > 0)) throw py::value_error("cell must be > 0");
            Mesh mesh;
            {
              py::gil_scoped_release unlocked;
              mesh = mesh_field(f, s->bounds, o);
            }
            const py::ssize_t n = py::ssize_t(mesh.positions.size()),
                              m = py::ssize_t(mesh.triangles.size());
            py::array_t<double> positions({n, py::ssize_t(3)}), normals({n, py::ssize_t(3)}),
                corners({m, py::ssize_t(3), py::ssize_t(3)});
            py::array_t<std::uint32_t> triangles({m, py::ssize_t(3)});
            double *p = positions.mutable_data(), *q = normals.mutable_data(),
                   *c = corners.mutable_data();
            for (py::ssize_t i = 0; i < n; ++i)
              for (int k = 0; k < 3; ++k)
                p[3 * i + k] = mesh.positions[i][k], q[3 * i + k] = mesh.normals[i][k];
            std::uint32_t* t = triangles.mutable_data();
            for (py::ssize_t i = 0; i < m; ++i)
              for (int j = 0; j < 3; ++j) {
                t[3 * i + j] = mesh.triangles[i][j];
                for (int k = 0; k < 3; ++k) c[9 * i + 3 * j + k] = mesh.normals[t[3 * i + j]][k];
              }
            for (const Mesh::SplitNormal& s : mesh.split_normals)
              for (int k = 0; k < 3; ++k) c[9 * s.triangle + 3 * s.corner + k] = s.normal[k];
            return py::dict(py::arg("positions") = positions, py::arg("normals") = normals,
                            py::arg("triangles") = triangles, py::arg("corner_normals") = corners,
                            py::arg("cell") = o.cell);
          },
          py::arg("field") = py::none(), py::arg("cell") = py::none(),
          "The surface as a dual-contouring mesh in memory: positions and normals (n, 3),\n"
          "triangles (m, 3; counter-clockwise from outside), corner_normals (m, 3, 3; the\n"
          "exact gradient, each side's own at sharp edges), and the cell size used.")
      .def("__repr__", [](const Scene& s) { return "<asperity.Scene " + s.path + ">"; });

  m.def(
      "read_image",
      [](const std::string& path) {
        Image image;
        {
          py::gil_scoped_release unlocked;
          image = read_image(path);
        }
        py::dict d;
        for (int c = 0; c < image.channels; ++c) {
          py::array_t<float> a({image.height, image.width});
          float* out = a.mutable_data();
          for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x) *out++ = image.at(x, y)[c];
          d[py::str(image.channel_names[std::size_t(c)])] = a;
        }
        return d;
      },
      py::arg("path"),
      "An image file (.exr, .png) as a dict of channel name -> float32 array (h, w): an EXR\n"
      "from asperity render has R G B A N.X N.Y N.Z Z evals status.");
  m.def("load", &load, py::arg("path"), py::arg("params") = ParamValues{},
        "Load a scene file; params sets [params] values (name -> number).");
  m.def("parse", &parse, py::arg("text"), py::arg("path") = "<string>",
        py::arg("params") = ParamValues{},
        "Load a scene from TOML text (path names it in errors).");
}
