// The Python module `unscene` (its native part, unscene._native): houses, episodes, the Env
// with Habitat's sensor names, the built-in agents, the run recorder, rendering and the
// viewer. Every function calls the same library code as the CLI (docs/python.md); the pure
// Python package in viewer/python/unscene/ arranges it into submodules.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "agent/presets.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode.h"
#include "sim/episode_frame.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/house_generator.h"
#include "sim/house_plan.h"
#include "sim/io.h"
#include "viewer/run/recorder.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/render_episode.h"
#include "viewer/web/web_server.h"

namespace py = pybind11;

namespace unscene {
namespace {

constexpr std::array<Action, 4> kActions = {Action::stop, Action::move_forward, Action::turn_left,
                                            Action::turn_right};

// An action from Habitat's names (either case), its integer id, or {"action": ...}.
Action to_action(const py::handle& value) {
  if (py::isinstance<py::dict>(value)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(value);
    if (!d.contains("action")) throw py::value_error("an action dict needs the key 'action'");
    return to_action(d["action"]);
  }
  if (py::isinstance<py::str>(value)) {
    std::string name = value.cast<std::string>();
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    if (const auto a = parse_action(name)) return *a;
    throw py::value_error("unknown action '" + value.cast<std::string>() +
                          "' (known: STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT)");
  }
  if (py::isinstance<py::int_>(value) || py::hasattr(value, "__index__")) {
    const long id = py::int_(py::reinterpret_borrow<py::object>(value)).cast<long>();
    if (id < 0 || id > 3)
      throw py::value_error("action id " + std::to_string(id) +
                            " out of range (0 STOP, 1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT)");
    return kActions[id];
  }
  throw py::type_error("an action is a name, an integer id or {'action': ...}");
}

py::array_t<double> vector3(const Vec3& v) {
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) m(i) = v[i];
  return a;
}

Vec3 to_vec3(const py::handle& value, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.size() != 3) throw py::value_error(std::string(what) + " must be 3 numbers");
  const double* p = a.data();
  return {p[0], p[1], p[2]};
}

std::optional<Eigen::Vector2d> to_point(const py::handle& value, const char* what) {
  if (value.is_none()) return std::nullopt;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.size() != 2 || !std::isfinite(a.data()[0]) || !std::isfinite(a.data()[1]))
    throw py::value_error(std::string("debug['") + what +
                          "'] must be 2 finite numbers (the episode frame, as gps)");
  return Eigen::Vector2d(a.data()[0], a.data()[1]);
}

py::object point_or_none(const std::optional<Eigen::Vector2d>& p) {
  if (!p) return py::none();
  py::array_t<double> a(2);
  a.mutable_at(0) = p->x();
  a.mutable_at(1) = p->y();
  return a;
}

// Habitat's metrics names where it has them (distance_to_goal), ours beside them.
py::dict metrics_dict(const EpisodeMetrics& m) {
  py::dict d;
  d["success"] = m.success ? 1.0 : 0.0;
  d["spl"] = m.spl;
  d["distance_to_goal"] = m.final_distance;
  d["path_length"] = m.path_length;
  d["geodesic_distance"] = m.geodesic_distance;
  d["steps"] = m.steps;
  d["collisions"] = m.collisions;
  d["called_stop"] = m.called_stop;
  d["stopped_in"] = m.stopped_in ? py::cast(std::string(name_of(*m.stopped_in))) : py::none();
  d["outcome"] = std::string(name_of(m.outcome));
  if (m.point_error) d["point_error"] = *m.point_error;
  if (m.map_confusion) d["map_miou"] = confusion_miou(*m.map_confusion);
  if (m.agent_error) d["error"] = *m.agent_error;
  return d;
}

py::dict summary_dict(const RunSummary& s) {
  py::dict d;
  d["episodes"] = s.episodes;
  d["success"] = s.success;
  d["spl"] = s.spl;
  d["mean_path_length"] = s.path_length;
  d["mean_geodesic_distance"] = s.geodesic_distance;
  py::dict outcomes;
  for (int o = 0; o < static_cast<int>(s.outcomes.size()); ++o)
    outcomes[py::str(std::string(name_of(static_cast<Outcome>(o))))] = s.outcomes[o];
  d["outcomes"] = outcomes;
  return d;
}

// The observation keys, in Habitat's names (docs/python.md).
const std::vector<std::string> kObservationKeys = {
    "rgb", "depth", "gps", "compass", "pointgoal_with_gps_compass", "roomgoal"};

// An Env with the sensors it owns; the house outlives it (pybind11 keep_alive).
class PyEnv {
 public:
  PyEnv(const House& house, const std::string& renderer, int resolution, int max_steps)
      : house_(house), renderer_(renderer) {
    if (renderer != "none") {
      CameraSettings camera;
      camera.width = camera.height = resolution;
      check_camera(camera);
      sensors_ = std::make_unique<RendererSensors>(make_renderer(renderer, house.scene, camera));
    }
    EnvSettings settings;
    if (max_steps < 1) throw Error("max_steps must be at least 1");
    settings.max_steps = max_steps;
    env_ = std::make_unique<Env>(house, sensors_.get(), settings);
  }

  Observation reset(const Episode& episode) {
    if (!house_.scene.plan.id.empty() && episode.scene_id != house_.scene.plan.id)
      throw Error("episode '" + episode.episode_id + "' is in house '" + episode.scene_id +
                  "', not in this Env's '" + house_.scene.plan.id + "'");
    return env_->reset(episode);
  }
  Observation step(Action action) {
    if (env_->done()) throw Error("the episode is over: reset() the Env first");
    return env_->step(action);
  }

  const House& house() const { return house_; }
  const Env& env() const { return *env_; }
  const std::string& renderer() const { return renderer_; }
  bool has_sensors() const { return sensors_ != nullptr; }

 private:
  const House& house_;
  std::string renderer_;
  std::unique_ptr<RendererSensors> sensors_;
  std::unique_ptr<Env> env_;
};

// The goal vector Habitat's PointGoalWithGPSCompassSensor gives (polar: distance, angle left
// of the heading positive), to the episode's P_GT.
py::array_t<float> pointgoal(const PyEnv& env) {
  const Env& e = env.env();
  const EpisodeFrame frame(e.episode().start_pose());
  const Eigen::Vector2d ahead_right =
      to_agent_frame(frame.from_world(e.pose().position), frame.compass(e.pose().yaw),
                     frame.from_world(e.episode().goal_position()));
  py::array_t<float> a(2);
  a.mutable_at(0) = static_cast<float>(ahead_right.norm());
  a.mutable_at(1) = static_cast<float>(std::atan2(-ahead_right.y(), ahead_right.x()));
  return a;
}

// An observation item; images are views of the observation's own buffers (no copy).
py::object observation_item(const py::object& self, const std::string& key) {
  const Observation& o = self.cast<const Observation&>();
  if (key == "rgb") {
    if (o.rgb.empty()) throw py::key_error("rgb (the Env has renderer='none')");
    return py::array_t<uint8_t>({o.height, o.width, 3}, o.rgb.data(), self);
  }
  if (key == "depth") {
    if (o.depth.empty()) throw py::key_error("depth (the Env has renderer='none')");
    return py::array_t<float>({o.height, o.width, 1}, o.depth.data(), self);
  }
  if (key == "gps") {
    py::array_t<float> a(2);
    a.mutable_at(0) = static_cast<float>(o.gps.x());
    a.mutable_at(1) = static_cast<float>(o.gps.y());
    return a;
  }
  if (key == "compass") {
    py::array_t<float> a(1);
    a.mutable_at(0) = static_cast<float>(o.compass);
    return a;
  }
  if (key == "roomgoal") {
    py::array_t<int64_t> a(1);
    a.mutable_at(0) = index_of(o.target);
    return a;
  }
  if (key == "pointgoal_with_gps_compass") {
    if (!py::hasattr(self, "_pointgoal")) throw py::key_error(key);
    return self.attr("_pointgoal");
  }
  throw py::key_error(key);
}

std::vector<std::string> observation_keys(const Observation& o) {
  std::vector<std::string> keys;
  for (const std::string& k : kObservationKeys)
    if (!((k == "rgb" || k == "depth") && o.rgb.empty())) keys.push_back(k);
  return keys;
}

// Wraps a new observation for Python, with the goal vector of the Env's pose.
py::object observation_object(Observation&& o, const PyEnv& env) {
  py::object obj = py::cast(std::move(o));
  obj.attr("_pointgoal") = pointgoal(env);
  return obj;
}

// AgentDebug from the dict a Python agent logs (or make_agent's debug() gave).
AgentDebug to_debug(const py::handle& value, std::vector<std::pair<std::string, double>>& scalars,
                    std::vector<std::pair<std::string, Image>>& images) {
  AgentDebug d;
  if (value.is_none()) return d;
  if (!py::isinstance<py::dict>(value)) throw py::type_error("debug must be a dict or None");
  for (const auto& [key_handle, item] : py::reinterpret_borrow<py::dict>(value)) {
    const std::string key = py::str(key_handle);
    if (key == "predicted_point") {
      d.predicted_point = to_point(item, "predicted_point");
    } else if (key == "waypoint") {
      d.waypoint = to_point(item, "waypoint");
    } else if (key == "plan") {
      if (item.is_none()) continue;
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(item);
      if (!a || a.ndim() != 2 || a.shape(1) != 2)
        throw py::value_error("debug['plan'] must be an N x 2 array of episode-frame points");
      for (py::ssize_t i = 0; i < a.shape(0); ++i) d.plan.emplace_back(a.at(i, 0), a.at(i, 1));
    } else if (key == "beliefs") {
      if (item.is_none()) continue;
      const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(item);
      if (!a || a.ndim() != 4 || a.shape(0) != kNumTargetTypes || a.shape(1) != 3 ||
          a.shape(2) != a.shape(3) || a.shape(2) < 4 || a.shape(2) > 256)
        throw py::value_error(
            "debug['beliefs'] must be a 5 x 3 x N x N array (type, class, row, col) of "
            "probabilities, N from 4 to 256");
      BeliefMaps b(static_cast<int>(a.shape(2)));
      std::copy(a.data(), a.data() + a.size(), b.probability.begin());
      for (float p : b.probability)
        if (!(p >= 0 && p <= 1))
          throw py::value_error("debug['beliefs'] holds a value outside [0, 1]");
      d.beliefs = std::move(b);
    } else if (key == "scalars") {
      if (item.is_none()) continue;
      if (!py::isinstance<py::dict>(item)) throw py::type_error("debug['scalars'] must be a dict");
      for (const auto& [name, v] : py::reinterpret_borrow<py::dict>(item))
        scalars.emplace_back(py::str(name),
                             py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>());
    } else if (key == "images") {
      if (item.is_none()) continue;
      if (!py::isinstance<py::dict>(item)) throw py::type_error("debug['images'] must be a dict");
      for (const auto& [name, array] : py::reinterpret_borrow<py::dict>(item)) {
        const auto a =
            py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(array);
        if (!a || !(a.ndim() == 2 || (a.ndim() == 3 && (a.shape(2) == 3 || a.shape(2) == 1))))
          throw py::value_error("debug['images']['" + std::string(py::str(name)) +
                                "'] must be an H x W x 3 (or H x W) uint8 array");
        Image image;
        image.height = static_cast<int>(a.shape(0));
        image.width = static_cast<int>(a.shape(1));
        const bool colour = a.ndim() == 3 && a.shape(2) == 3;
        image.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
        const uint8_t* p = a.data();
        for (size_t i = 0; i < static_cast<size_t>(image.width) * image.height; ++i)
          for (int c = 0; c < 3; ++c) image.rgb[3 * i + c] = colour ? p[3 * i + c] : p[i];
        images.emplace_back(py::str(name), std::move(image));
      }
    } else {
      throw py::key_error("debug['" + key +
                          "']: known keys are predicted_point, waypoint, plan, beliefs, scalars, "
                          "images");
    }
  }
  return d;
}

py::dict debug_dict(const AgentDebug& d) {
  py::dict out;
  out["predicted_point"] = point_or_none(d.predicted_point);
  out["waypoint"] = point_or_none(d.waypoint);
  py::array_t<double> plan({static_cast<py::ssize_t>(d.plan.size()), py::ssize_t{2}});
  for (size_t i = 0; i < d.plan.size(); ++i) {
    plan.mutable_at(i, 0) = d.plan[i].x();
    plan.mutable_at(i, 1) = d.plan[i].y();
  }
  out["plan"] = plan;
  if (d.beliefs) {
    const int n = d.beliefs->size;
    py::array_t<float> b({kNumTargetTypes, 3, n, n});
    std::copy(d.beliefs->probability.begin(), d.beliefs->probability.end(), b.mutable_data());
    out["beliefs"] = b;
  } else {
    out["beliefs"] = py::none();
  }
  return out;
}

// A built-in preset as a Python agent, on one Env (oracles read its ground truth).
class PyAgent {
 public:
  PyAgent(const AgentOptions& options, const PyEnv& env, uint64_t seed)
      : options_(options), env_(env), seed_(seed) {
    check_agent_options(options_);
    if (agent_needs_images(options_) && !env.has_sensors())
      throw Error("preset '" + options_.preset + "' sees images: make the Env with a renderer");
  }
  // A new agent for each episode, as `unscene run` makes one.
  void reset(const Observation& first) {
    agent_ = make_agent(options_, env_.env().ground_truth(), seed_++);
    agent_->reset(first);
  }
  std::string act(const Observation& o) {
    if (!agent_) throw Error("reset() the agent with the episode's first observation");
    return std::string(name_of(agent_->act(o)));
  }
  AgentDebug debug() const { return agent_ ? agent_->debug() : AgentDebug{}; }

 private:
  AgentOptions options_;
  const PyEnv& env_;
  uint64_t seed_;
  std::unique_ptr<Agent> agent_;
};

// The web viewer, serving on a thread of its own until stop().
class PyViewer {
 public:
  PyViewer(const std::vector<std::filesystem::path>& runs, const std::string& host, int port)
      : server_(std::make_unique<WebServer>(runs)), host_(host) {
    port_ = server_->bind(host, port);
    thread_ = std::thread([this] { server_->serve(); });
  }
  ~PyViewer() { stop(); }
  void stop() {
    if (!thread_.joinable()) return;
    server_->stop();
    thread_.join();
  }
  int port() const { return port_; }
  std::string url() const {
    const bool v6 = host_.find(':') != std::string::npos;
    return "http://" + (v6 ? "[" + host_ + "]" : host_) + ":" + std::to_string(port_) + "/";
  }

 private:
  std::unique_ptr<WebServer> server_;
  std::string host_;
  int port_ = 0;
  std::thread thread_;
};

// The C++ loop the Python one is measured against: the same Env, sensors and actions.
double native_steps_per_second(const House& house, const Episode& episode,
                               const std::string& renderer, int resolution, int steps) {
  PyEnv env(house, renderer, resolution, 1 << 30);
  env.reset(episode);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) env.step(i % 8 == 7 ? Action::turn_left : Action::move_forward);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return steps / std::max(s, 1e-9);
}

}  // namespace
}  // namespace unscene

PYBIND11_MODULE(_native, m) {
  using namespace unscene;
  m.doc() = "unscene's native part; import unscene instead (docs/python.md)";
  py::register_exception<Error>(m, "Error", PyExc_RuntimeError);

  m.attr("ROOM_TYPES") = [] {
    std::vector<std::string> names;
    for (int t = 0; t < kNumTargetTypes; ++t) names.emplace_back(name_of(static_cast<RoomType>(t)));
    return names;
  }();
  m.attr("ACTIONS") = std::vector<std::string>{"STOP", "MOVE_FORWARD", "TURN_LEFT", "TURN_RIGHT"};
  m.def("presets", &preset_names, "The built-in agent presets");
  m.def("default_models_dir", &default_models_dir);

  py::class_<House>(m, "House")
      .def_property_readonly("id", [](const House& h) { return h.plan().id; })
      .def_property_readonly("room_types",
                             [](const House& h) {
                               std::vector<std::string> types;
                               for (const auto& room : h.plan().rooms)
                                 types.emplace_back(name_of(room.type));
                               return types;
                             })
      .def("__repr__", [](const House& h) { return "<unscene.House " + h.plan().id + ">"; });

  py::class_<HouseSet>(m, "HouseSet")
      .def(py::init<std::filesystem::path>(), py::arg("dir"))
      .def("ids", &HouseSet::ids)
      .def_property_readonly("dir", &HouseSet::dir)
      .def("__contains__", &HouseSet::has)
      .def("__len__", [](const HouseSet& s) { return s.ids().size(); })
      .def("__iter__", [](const HouseSet& s) { return py::iter(py::cast(s.ids())); })
      .def("__getitem__", &HouseSet::get, py::return_value_policy::reference_internal,
           py::call_guard<py::gil_scoped_release>())
      .def("__repr__", [](const HouseSet& s) {
        return "<unscene.HouseSet " + s.dir().string() + ": " + std::to_string(s.ids().size()) +
               " houses>";
      });

  m.def(
      "generate_houses",
      [](const std::string& split, int count, uint64_t seed, const std::filesystem::path& out) {
        const auto s = parse_split(split);
        if (!s) throw py::value_error("split must be train, val or test, not '" + split + "'");
        if (count < 1) throw py::value_error("count must be at least 1");
        make_directories(out);
        for (int i = 0; i < count; ++i) {
          const HousePlan plan = generate_house(*s, seed, i);
          save_house_plan(plan, (out / (plan.id + ".house.json")).string());
        }
      },
      py::arg("split"), py::arg("count"), py::arg("seed"), py::arg("out"),
      py::call_guard<py::gil_scoped_release>());
  m.def(
      "load_house",
      [](const std::filesystem::path& path) { return House::build(load_house_plan(path)); },
      py::arg("path"), py::call_guard<py::gil_scoped_release>());

  py::class_<Episode>(m, "Episode")
      .def_readonly("episode_id", &Episode::episode_id)
      .def_readonly("scene_id", &Episode::scene_id)
      .def_property_readonly("start_position",
                             [](const Episode& e) { return vector3(e.start_position); })
      .def_readonly("start_yaw", &Episode::start_yaw)
      .def_property_readonly("target",
                             [](const Episode& e) { return std::string(name_of(e.target)); })
      .def_readonly("geodesic_distance", &Episode::geodesic_distance)
      .def_property_readonly("goal_position",
                             [](const Episode& e) { return vector3(e.goal_position()); })
      .def_property_readonly("aim_position",
                             [](const Episode& e) { return vector3(e.aim_position); })
      .def("__repr__", [](const Episode& e) {
        return "<unscene.Episode " + e.episode_id + ": " + e.scene_id + ", " +
               std::string(name_of(e.target)) + ">";
      });
  m.def(
      "generate_episodes",
      [](const HouseSet& houses, int count, uint64_t seed,
         std::optional<std::vector<std::string>> ids) {
        if (count < 1) throw py::value_error("count must be at least 1");
        return generate_episodes(houses, ids ? *ids : houses.ids(), count, seed);
      },
      py::arg("houses"), py::arg("count"), py::arg("seed"), py::arg("house_ids") = py::none(),
      py::call_guard<py::gil_scoped_release>());
  m.def("load_episodes", &load_episodes, py::arg("path"));
  m.def("save_episodes", &save_episodes, py::arg("episodes"), py::arg("path"));

  py::class_<Observation>(m, "Observations", py::dynamic_attr(),
                          "One step's observations, a read-only mapping in Habitat's names")
      .def("__getitem__", [](const py::object& self,
                             const std::string& key) { return observation_item(self, key); })
      .def("__contains__",
           [](const Observation& o, const std::string& key) {
             const auto keys = observation_keys(o);
             return std::find(keys.begin(), keys.end(), key) != keys.end();
           })
      .def("keys", &observation_keys)
      .def("__iter__", [](const Observation& o) { return py::iter(py::cast(observation_keys(o))); })
      .def("__len__", [](const Observation& o) { return observation_keys(o).size(); })
      .def(
          "get",
          [](const py::object& self, const std::string& key, py::object fallback) -> py::object {
            try {
              return observation_item(self, key);
            } catch (const py::key_error&) {
              return fallback;
            }
          },
          py::arg("key"), py::arg("default") = py::none())
      .def_readonly("step", &Observation::step)
      .def_property_readonly("target",
                             [](const Observation& o) { return std::string(name_of(o.target)); })
      .def_property_readonly("previous_action", [](const Observation& o) -> py::object {
        if (!o.previous_action) return py::none();
        return py::cast(std::string(name_of(*o.previous_action)));
      });

  py::class_<PyEnv>(m, "Env")
      .def(py::init<const House&, const std::string&, int, int>(), py::arg("house"),
           py::arg("renderer") = "embree", py::arg("resolution") = 256, py::arg("max_steps") = 500,
           py::keep_alive<1, 2>())
      .def(
          "reset",
          [](PyEnv& env, const Episode& episode) {
            Observation o;
            {
              py::gil_scoped_release release;
              o = env.reset(episode);
            }
            return observation_object(std::move(o), env);
          },
          py::arg("episode"))
      .def(
          "step",
          [](PyEnv& env, const py::object& action) {
            const Action a = to_action(action);
            Observation o;
            {
              py::gil_scoped_release release;
              o = env.step(a);
            }
            return observation_object(std::move(o), env);
          },
          py::arg("action"))
      .def_property_readonly("episode_over", [](const PyEnv& env) { return env.env().done(); })
      .def("get_metrics", [](const PyEnv& env) { return metrics_dict(env.env().metrics()); })
      .def_property_readonly("episode", [](const PyEnv& env) { return env.env().episode(); })
      .def_property_readonly("house", &PyEnv::house, py::return_value_policy::reference_internal)
      .def_property_readonly("renderer", &PyEnv::renderer)
      // Ground truth, for oracles and training data.
      .def_property_readonly("position",
                             [](const PyEnv& env) { return vector3(env.env().pose().position); })
      .def_property_readonly("yaw", [](const PyEnv& env) { return env.env().pose().yaw; })
      .def(
          "distance_to_target",
          [](const PyEnv& env, const py::object& position) {
            const Vec3 p =
                position.is_none() ? env.env().pose().position : to_vec3(position, "position");
            return env.env().ground_truth().distance_to_target(p);
          },
          py::arg("position") = py::none())
      .def(
          "geodesic_distance",
          [](const PyEnv& env, const py::object& a, const py::object& b) {
            return env.env().ground_truth().geodesic_distance(to_vec3(a, "a"), to_vec3(b, "b"));
          },
          py::arg("a"), py::arg("b"))
      .def(
          "ego_crops",
          [](const PyEnv& env) {
            const auto crops = env.env().ground_truth().ego_crops(env.env().pose());
            const int n = static_cast<int>(std::lround(std::sqrt(crops[0].size())));
            py::array_t<uint8_t> a({kNumTargetTypes, n, n});
            for (int t = 0; t < kNumTargetTypes; ++t)
              std::copy(crops[t].begin(), crops[t].end(), a.mutable_data(t, 0, 0));
            return a;
          },
          "The true 3-class maps (0 outside, 1 house, 2 the type) of the five types around the "
          "agent, 64 x 64 cells over 26 m, heading up");

  py::class_<PyAgent>(m, "Agent")
      .def(py::init([](const std::string& preset, const PyEnv& env, const std::string& nav,
                       uint64_t seed, const std::string& models_dir) {
             AgentOptions options(preset, nav);
             options.models_dir = models_dir;
             return std::make_unique<PyAgent>(options, env, seed);
           }),
           py::arg("preset"), py::arg("env"), py::arg("nav") = "planner", py::arg("seed") = 0,
           py::arg("models_dir") = "", py::keep_alive<1, 3>())
      .def("reset", &PyAgent::reset, py::arg("observations"),
           py::call_guard<py::gil_scoped_release>())
      .def("act", &PyAgent::act, py::arg("observations"), py::call_guard<py::gil_scoped_release>())
      .def("debug", [](const PyAgent& a) { return debug_dict(a.debug()); });

  py::class_<RunRecorder>(m, "RunRecorder")
      .def(py::init([](const std::filesystem::path& out, const std::filesystem::path& houses,
                       const std::string& agent, const std::string& nav,
                       const std::string& episodes, const std::string& renderer, int resolution,
                       const std::string& config_json, bool overwrite, const std::string& command) {
             RecorderOptions o;
             o.out = out;
             o.houses = houses;
             o.agent = agent;
             o.nav = nav;
             o.episodes = episodes;
             o.renderer = renderer;
             o.resolution = resolution;
             o.config_json = config_json;
             o.overwrite = overwrite;
             o.command = command;
             return std::make_unique<RunRecorder>(o);
           }),
           py::arg("out"), py::arg("houses"), py::arg("agent"), py::arg("nav"), py::arg("episodes"),
           py::arg("renderer"), py::arg("resolution"), py::arg("config_json"), py::arg("overwrite"),
           py::arg("command"))
      .def(
          "start_episode",
          [](RunRecorder& r, const PyEnv& env) {
            r.start_episode(env.house(), env.env(), env.renderer());
          },
          py::arg("env"), py::keep_alive<1, 2>())
      .def(
          "log_step",
          [](RunRecorder& r, const py::object& action, const py::object& debug) {
            std::vector<std::pair<std::string, double>> scalars;
            std::vector<std::pair<std::string, Image>> images;
            const AgentDebug d = to_debug(debug, scalars, images);
            r.log_step(to_action(action), d, scalars, images);
          },
          py::arg("action"), py::arg("debug") = py::none())
      .def(
          "end_episode",
          [](RunRecorder& r, std::optional<std::string> error) {
            return metrics_dict(r.end_episode(error));
          },
          py::arg("error") = py::none())
      .def("close", [](RunRecorder& r) { return summary_dict(r.close()); })
      .def_property_readonly("out", &RunRecorder::out)
      .def_property_readonly("episodes", &RunRecorder::episodes);

  m.def(
      "render",
      [](const std::filesystem::path& run, const std::string& episode,
         const std::filesystem::path& out, int scale, int fps, bool frames) {
        VideoOptions options;
        options.scale = scale;
        options.fps = fps;
        options.frames = frames;
        check_video_options(options);
        return render_episode(run, episode, options, out);
      },
      py::arg("run"), py::arg("episode"), py::arg("out") = std::filesystem::path(),
      py::arg("scale") = 1, py::arg("fps") = 10, py::arg("frames") = false,
      py::call_guard<py::gil_scoped_release>());

  py::class_<PyViewer>(m, "Viewer")
      .def(py::init<const std::vector<std::filesystem::path>&, const std::string&, int>(),
           py::arg("runs"), py::arg("host") = "127.0.0.1", py::arg("port") = 0)
      .def_property_readonly("port", &PyViewer::port)
      .def_property_readonly("url", &PyViewer::url)
      .def("stop", &PyViewer::stop, py::call_guard<py::gil_scoped_release>());

  m.def("native_steps_per_second", &native_steps_per_second, py::arg("house"), py::arg("episode"),
        py::arg("renderer"), py::arg("resolution"), py::arg("steps"),
        py::call_guard<py::gil_scoped_release>(),
        "The same Env loop in C++ alone, for the Python benchmark (docs/performance.md)");
}
