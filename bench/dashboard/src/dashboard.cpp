#include "scv/dashboard/dashboard.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "scv/common/json.hpp"
#include "scv/dds/participant.hpp"
#include "scv/faults/fault_cli.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/supervisor/security.hpp"
// last: it includes <resolv.h>, whose _res macro breaks Eigen headers included after it
#include <httplib.h>

namespace scv::dashboard {
using scv::common::Json;
using Clock = std::chrono::steady_clock;
namespace sdds = scv::dds;

namespace {

// A heartbeat comes every 100 ms; none for 1 s means the service is not running any more. Not
// tighter: on a loaded machine heartbeats of a live service arrive 0.3-0.5 s apart (the supervisor
// itself waits bench.liveliness_timeout_s, 2 s, before it calls a service hung).
constexpr double kAliveWithinS = 1.0;
// The page shows a ledger, not a log: older events are dropped past this many.
constexpr size_t kMaxEvents = 500;

Json num(double v) { return std::isfinite(v) ? Json(v) : Json(); }

std::string readWhole(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return {};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

ListenAddress parseListen(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument("'" + text + "' is not ADDR:PORT");
  ListenAddress a;
  a.host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (!scv::dds::isIpv4Address(a.host))
    throw std::invalid_argument("'" + text + "': '" + a.host + "' is not a dotted-quad IPv4 address");
  size_t pos = 0;
  try {
    a.port = std::stoi(port, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (port.empty() || pos != port.size() || a.port < 0 || a.port > 65535)
    throw std::invalid_argument("'" + text + "': port '" + port + "' is not 0..65535");
  return a;
}

bool isLoopback(const std::string& host) { return host.rfind("127.", 0) == 0; }

std::string randomToken() {
  std::ifstream f("/dev/urandom", std::ios::binary);
  std::array<unsigned char, 16> b{};
  if (!f.read(reinterpret_cast<char*>(b.data()), b.size())) throw std::runtime_error("cannot read /dev/urandom");
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned char c : b) {
    s += hex[c >> 4];
    s += hex[c & 15];
  }
  return s;
}

std::string defaultWebDir() { return std::string(SCV_SOURCE_DIR) + "/bench/dashboard/web"; }

struct Dashboard::Impl {
  DashboardOptions opt;
  httplib::Server http;
  std::atomic<bool> quit{false};
  // serve() and stop() may race (stop before listening began): listening starts only if not quit.
  std::mutex serve_m;
  bool serving = false;
  std::atomic<bool> listen_done{false};

  // ---- what the topics brought (the DDS listener threads write, the HTTP threads read) ----
  std::mutex m;
  bool attached = false;
  scv::supervisor::LiveBenchState bench;
  Json limits;  // the scenario's actuator limits (null: unknown)
  std::optional<sdds::PlantTruth> truth;
  std::optional<sdds::SensorSample> sensor;
  std::optional<sdds::ControlCommand> command;   // the newest
  std::optional<sdds::ControlCommand> computed;  // the newest whose step the controller solved
  std::optional<sdds::ActuatorState> actuator;
  std::map<std::string, uint64_t> counts;
  struct Heard {
    sdds::ServiceStatus status;
    Clock::time_point at;
    // heard within kAliveWithinS and not failed: what the page shows as up
    bool alive(Clock::time_point now) const {
      return std::chrono::duration<double>(now - at).count() < kAliveWithinS &&
             status.state() != static_cast<int>(sdds::ServiceState::kFailed);
    }
  };
  std::map<std::string, Heard> services;
  std::deque<Json> events;  // bench events and the fault commands sent from here, in arrival order
  uint64_t events_total = 0;
  std::string bench_phase = "waiting";  // waiting, running, completed, failed (from BenchEvent)

  std::unique_ptr<sdds::Participant> participant;
  std::unique_ptr<sdds::Reader<sdds::PlantTruth>> r_truth;
  std::unique_ptr<sdds::Reader<sdds::SensorSample>> r_sensor;
  std::unique_ptr<sdds::Reader<sdds::ControlCommand>> r_command;
  std::unique_ptr<sdds::Reader<sdds::ActuatorState>> r_actuator;
  std::unique_ptr<sdds::Reader<sdds::ServiceStatus>> r_status;
  std::unique_ptr<sdds::Reader<sdds::BenchEvent>> r_event;

  void pushEvent(Json e) {
    events.push_back(std::move(e));
    ++events_total;
    if (events.size() > kMaxEvents) events.pop_front();
  }

  // Liveliness, state and misses of the four services.
  Json servicesJson(Clock::time_point now) {
    Json a = Json::array();
    for (const char* name : scv::hil::kServiceNames) {
      Json s = Json::object();
      s.set("name", name);
      auto it = services.find(name);
      if (it == services.end()) {
        s.set("alive", false).set("state", "unheard").set("deadline_misses", 0).set("heartbeat_age_s", Json());
      } else {
        const double age = std::chrono::duration<double>(now - it->second.at).count();
        const auto& st = it->second.status;
        static const char* states[] = {"starting", "ready", "running", "stopping", "failed"};
        const int k = st.state();
        s.set("alive", it->second.alive(now))
            .set("state", k >= 0 && k <= 4 ? states[k] : "unknown")
            .set("deadline_misses", st.deadline_misses())
            .set("ticks_done", st.ticks_done())
            .set("heartbeat_age_s", age);
      }
      a.push(std::move(s));
    }
    return a;
  }

  // The newest values (the stream's message and /api/state's "latest").
  Json latestJson() {
    Json j = Json::object();
    if (truth) {
      Json t = Json::object();
      t.set("t_s", truth->header().t_s()).set("z_m", num(truth->z_m())).set("theta_rad", num(truth->theta_rad()));
      t.set("q_radps", num(truth->q_radps())).set("planing_force_N", num(truth->planing_force_N()));
      t.set("contact", truth->contact());
      j.set("truth", std::move(t));
    }
    if (command) {
      Json c = Json::object();
      c.set("t_s", command->header().t_s()).set("step", command->step()).set("z_ref_m", num(command->z_ref_m()));
      c.set("delta_f_rad", num(command->delta_f_rad())).set("delta_c_rad", num(command->delta_c_rad()));
      if (computed) {
        c.set("status", computed->status()).set("solve_time_ms", num(computed->solve_time_ms()));
        c.set("iterations", computed->iterations()).set("deadline_missed", computed->deadline_missed());
      }
      j.set("command", std::move(c));
    }
    if (actuator) {
      Json a = Json::object();
      a.set("t_s", actuator->header().t_s()).set("delta_f_rad", num(actuator->delta_f_rad()));
      a.set("delta_c_rad", num(actuator->delta_c_rad()));
      a.set("travel_saturated", Json(Json::Array{actuator->travel_saturated()[0], actuator->travel_saturated()[1]}));
      a.set("rate_saturated", Json(Json::Array{actuator->rate_saturated()[0], actuator->rate_saturated()[1]}));
      j.set("actuator", std::move(a));
    }
    if (sensor) {
      Json v = Json::array();
      for (int i = 0; i < 4; ++i) v.push(sensor->valid()[i] ? num(sensor->value()[i]) : Json());
      j.set("sensor", std::move(v));
    }
    return j;
  }

  Json countsJson() {
    Json c = Json::object();
    for (const char* t : {"truth", "sensor", "command", "actuator", "status", "event"}) c.set(t, counts[t]);
    return c;
  }

  Json stateJson() {
    std::lock_guard lk(m);
    Json j = Json::object();
    j.set("attached", attached).set("domain", attached ? Json(bench.domain) : Json());
    j.set("run_dir", bench.run_dir).set("bench", bench_phase);
    j.set("limits", limits);
    j.set("latest", latestJson());
    j.set("counts", countsJson());
    j.set("services", servicesJson(Clock::now()));
    Json ev = Json::array();
    for (const auto& e : events) ev.push(e);
    j.set("events", std::move(ev));
    j.set("events_total", events_total);
    return j;
  }

  // One stream message: the newest values and the ledger events the client has not had yet.
  std::string streamMessage(uint64_t& sent_events) {
    std::lock_guard lk(m);
    Json j = Json::object();
    j.set("bench", bench_phase).set("limits", limits);
    j.set("latest", latestJson());
    j.set("counts", countsJson());
    j.set("services", servicesJson(Clock::now()));
    Json ev = Json::array();
    const uint64_t first = events_total - events.size();  // index of events.front()
    for (uint64_t i = std::max(sent_events, first); i < events_total; ++i) ev.push(events[i - first]);
    sent_events = events_total;
    j.set("events", std::move(ev));
    return "data: " + j.dump(0) + "\n\n";
  }

  bool authorised(const httplib::Request& req) const {
    if (opt.token.empty()) return true;
    if (req.get_header_value("X-Scv-Token") == opt.token) return true;
    return req.has_param("token") && req.get_param_value("token") == opt.token;
  }

  void routes() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (authorised(req)) return httplib::Server::HandlerResponse::Unhandled;
      res.status = 403;
      res.set_content("403: this dashboard needs its token (header X-Scv-Token or ?token=)\n", "text/plain");
      return httplib::Server::HandlerResponse::Handled;
    });
    auto file = [this](const std::string& name, const char* type) {
      return [this, name, type](const httplib::Request&, httplib::Response& res) {
        const std::string body = readWhole(opt.web_dir + "/" + name);
        if (body.empty()) {
          res.status = 500;
          res.set_content("cannot read " + opt.web_dir + "/" + name + "\n", "text/plain");
          return;
        }
        res.set_header("Cache-Control", "no-store");
        res.set_content(body, type);
      };
    };
    http.Get("/", file("index.html", "text/html; charset=utf-8"));
    http.Get("/dashboard.js", file("dashboard.js", "text/javascript; charset=utf-8"));
    http.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(stateJson().dump(0), "application/json");
    });
    http.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      auto sent = std::make_shared<uint64_t>(0);
      auto first = std::make_shared<bool>(true);
      const auto period = std::chrono::duration<double>(1.0 / opt.stream_hz);
      res.set_chunked_content_provider("text/event-stream",
                                       [this, sent, first, period](size_t, httplib::DataSink& sink) {
                                         if (quit) return false;
                                         if (*first) {
                                           *first = false;
                                           // the browser reconnects after 1 s when the server goes away (EventSource)
                                           const std::string retry = "retry: 1000\n\n";
                                           if (!sink.write(retry.data(), retry.size())) return false;
                                         } else {
                                           std::this_thread::sleep_for(period);
                                         }
                                         const std::string msg = streamMessage(*sent);
                                         return !quit && sink.write(msg.data(), msg.size());
                                       });
    });
    http.Post("/api/inject", [this](const httplib::Request& req, httplib::Response& res) {
      // the fields of the page's form, as `scvbench inject`'s arguments
      std::vector<std::string> args;
      auto field = [&](const char* name) { return req.has_param(name) ? req.get_param_value(name) : std::string(); };
      args.push_back(field("kind"));
      for (const char* o : {"target", "for", "at", "id"})
        if (!field(o).empty()) args.insert(args.end(), {std::string("--") + o, field(o)});
      std::istringstream params(field("params"));
      for (std::string p; params >> p;) args.push_back(p);
      const auto ms =
          std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
              .count();
      sendFault(args, "dash-" + std::to_string(ms % 100000000), /*inject=*/true, res);
    });
    http.Post("/api/clear", [this](const httplib::Request& req, httplib::Response& res) {
      std::vector<std::string> args;
      if (req.has_param("id") && !req.get_param_value("id").empty() && req.get_param_value("id") != "all")
        args.push_back(req.get_param_value("id"));
      sendFault(args, "", /*inject=*/false, res);
    });
    http.Post("/api/stop", [this](const httplib::Request&, httplib::Response& res) {
      std::ostringstream err;
      bool ok = false;
      if (opt.stop) {
        ok = opt.stop(err);
      } else {
        scv::supervisor::LiveBenchState b;
        {
          std::lock_guard lk(m);
          b = bench;
        }
        if (b.pid <= 0)
          err << "no bench of this user's is up on this domain (no state file names it)";
        else
          ok = scv::supervisor::signalLiveBench(b, err);
      }
      reply(res, ok ? 200 : 409, ok, ok ? "stopping" : err.str());
    });
  }

  static void reply(httplib::Response& res, int status, bool ok, const std::string& text) {
    res.status = status;
    res.set_content(Json::object().set("ok", ok).set("message", text).dump(0), "application/json");
  }

  void sendFault(const std::vector<std::string>& args, const std::string& default_id, bool inject,
                 httplib::Response& res) {
    scv::faults::FaultCommand cmd;
    try {
      cmd = inject ? scv::faults::parseInjectArgs(args, default_id) : scv::faults::parseClearArgs(args);
    } catch (const scv::faults::FaultError& e) {
      return reply(res, 400, false, e.what());
    }
    scv::supervisor::LiveBenchState b;
    {
      std::lock_guard lk(m);
      if (!attached) return reply(res, 409, false, "not attached to a bench yet");
      b = bench;
      // the services heard and since gone silent (the page shows them down) read no command; the
      // ones never heard are waited for, as they may only be in discovery
      b.down.clear();
      const auto now = Clock::now();
      for (const auto& [name, seen] : services)
        if (!seen.alive(now)) b.down.push_back(name);
    }
    std::ostringstream err;
    if (!scv::supervisor::publishFaultCommand(cmd, b, err)) return reply(res, 502, false, err.str());
    // The commands the page sent join its ledger here: a reader of the fault-command topic would
    // count as one of the readers `publishFaultCommand` waits for before it publishes.
    {
      std::lock_guard lk(m);
      Json j = Json::object();
      j.set("type", "command").set("t_s", truth ? Json(truth->header().t_s()) : Json()).set("source", "dashboard");
      j.set("action", inject ? "inject" : "clear").set("id", cmd.spec.id.empty() ? "all" : cmd.spec.id);
      j.set("kind", cmd.spec.kind)
          .set("target", cmd.spec.target)
          .set("duration_s", cmd.spec.duration_s ? Json(*cmd.spec.duration_s) : Json());
      pushEvent(std::move(j));
    }
    reply(res, 200, true, inject ? cmd.spec.id : (cmd.spec.id.empty() ? "all" : cmd.spec.id));
  }

  void subscribe() {
    // a secured bench is watched as its operator (the identity that may inject, clear and read)
    if (!bench.security_dir.empty())
      scv::supervisor::checkKeystore(bench.security_dir, {scv::supervisor::kOperatorIdentity});
    participant = std::make_unique<sdds::Participant>(
        bench.domain, "dashboard", bench.qos.empty() ? sdds::defaultQosFile() : bench.qos,
        sdds::parseNetworkArgs(bench.network),
        sdds::SecurityConfig{bench.security_dir, bench.security_dir.empty() ? "" : scv::supervisor::kOperatorIdentity});
    auto& p = *participant;
    // The callbacks only copy the sample under the lock: a reader that keeps up never makes the
    // bench's reliable writers wait.
    r_truth = p.makeReader<sdds::PlantTruth>();
    r_truth->start(
        [this](const sdds::PlantTruth& s, const auto&) {
          std::lock_guard lk(m);
          truth = s;
          ++counts["truth"];
        },
        {}, /*queue=*/false);
    r_sensor = p.makeReader<sdds::SensorSample>();
    r_sensor->start(
        [this](const sdds::SensorSample& s, const auto&) {
          std::lock_guard lk(m);
          sensor = s;
          ++counts["sensor"];
        },
        {}, false);
    r_command = p.makeReader<sdds::ControlCommand>();
    r_command->start(
        [this](const sdds::ControlCommand& c, const auto&) {
          std::lock_guard lk(m);
          command = c;
          if (c.computed()) computed = c;
          ++counts["command"];
        },
        {}, false);
    r_actuator = p.makeReader<sdds::ActuatorState>();
    r_actuator->start(
        [this](const sdds::ActuatorState& a, const auto&) {
          std::lock_guard lk(m);
          actuator = a;
          ++counts["actuator"];
        },
        {}, false);
    r_status = p.makeReader<sdds::ServiceStatus>();
    r_status->start(
        [this](const sdds::ServiceStatus& s, const auto&) {
          std::lock_guard lk(m);
          services[s.service().to_string()] = {s, Clock::now()};
          ++counts["status"];
        },
        {}, false);
    r_event = p.makeReader<sdds::BenchEvent>();
    r_event->start(
        [this](const sdds::BenchEvent& e, const auto&) {
          std::lock_guard lk(m);
          const std::string kind = e.kind().to_string();
          if (kind == "run_started") bench_phase = "running";
          if (kind == "run_completed") bench_phase = "completed";
          if (kind == "run_failed") bench_phase = "failed";
          Json j = Json::object();
          j.set("type", "event").set("t_s", e.header().t_s()).set("source", e.header().source().to_string());
          j.set("severity", e.severity()).set("kind", kind).set("text", e.text().to_string());
          pushEvent(std::move(j));
          ++counts["event"];
        },
        {}, false);
  }
};

Dashboard::Dashboard(DashboardOptions opt) : impl_(std::make_unique<Impl>()) {
  if (opt.web_dir.empty()) opt.web_dir = defaultWebDir();
  if (!(opt.stream_hz > 0 && opt.stream_hz <= 125)) throw std::invalid_argument("stream rate must be in (0, 125] Hz");
  impl_->opt = std::move(opt);
  impl_->routes();
}

Dashboard::~Dashboard() {
  stop();
  // the readers first: their callbacks use the state below
  impl_->r_truth.reset();
  impl_->r_sensor.reset();
  impl_->r_command.reset();
  impl_->r_actuator.reset();
  impl_->r_status.reset();
  impl_->r_event.reset();
  impl_->participant.reset();
}

int Dashboard::bind() {
  const auto& l = impl_->opt.listen;
  if (!isLoopback(l.host) && impl_->opt.token.empty())
    throw std::runtime_error("listening on " + l.host + " (off loopback) needs a token");
  int port = l.port;
  if (port == 0)
    port = impl_->http.bind_to_any_port(l.host);
  else if (!impl_->http.bind_to_port(l.host, port))
    port = -1;
  if (port < 0) throw std::runtime_error("cannot listen on " + l.host + ":" + std::to_string(l.port));
  return port;
}

void Dashboard::attach(const scv::supervisor::LiveBenchState& bench) {
  Json limits;
  if (!bench.run_dir.empty()) {
    // the limits the page draws: the resolved scenario the services run
    try {
      const auto sc = scv::hil::loadScenario(bench.run_dir + "/scenario.resolved.yaml");
      limits = Json::array();
      for (const auto& ch : sc.actuator.channel) {
        Json c = Json::object();
        c.set("travel_limit", ch.travel_limit).set("travel_min_rad", ch.travel_min_rad);
        c.set("travel_max_rad", ch.travel_max_rad);
        limits.push(std::move(c));
      }
    } catch (const std::exception&) {
      limits = Json();  // unknown: the page draws none
    }
  }
  {
    std::lock_guard lk(impl_->m);
    impl_->bench = bench;
    impl_->limits = limits;
  }
  impl_->subscribe();
  std::lock_guard lk(impl_->m);
  impl_->attached = true;
}

void Dashboard::serve() {
  {
    std::lock_guard lk(impl_->serve_m);
    if (impl_->quit) return;
    impl_->serving = true;
  }
  impl_->http.listen_after_bind();
  impl_->listen_done = true;
}

void Dashboard::stop() {
  bool serving = false;
  {
    std::lock_guard lk(impl_->serve_m);
    impl_->quit = true;
    serving = impl_->serving;
  }
  if (!serving) return;
  // httplib's stop() acts only on a server that is listening
  while (!impl_->http.is_running() && !impl_->listen_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl_->http.stop();
}

}  // namespace scv::dashboard
