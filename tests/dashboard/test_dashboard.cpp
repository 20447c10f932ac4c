// The live bench view against a real bench: `scvbench up --dashboard` (real time, hil-step at rest
// with the baseline controller: late commands on a loaded machine make a 1 m step diverge, and
// a diverged plant hides what is tested here) read with
// httplib's client, and the page itself in headless Chromium. DDS domain 199 (every test: they run
// serially), run directories and screenshots under build/test-runs/dashboard.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <memory>
#include <regex>

#include "bench_test_support.hpp"

namespace {

using namespace scv::test;

const fs::path kRoot = testRunsRoot("dashboard");
constexpr int kDomain = 199;

// Every test's bench has its own state file: another `scvbench up` of the user's is left alone.
void privateState(const std::string& name) {
  fs::create_directories(kRoot);
  const fs::path state = kRoot / (name + ".state.json");
  fs::remove(state);
  ::setenv("SCVBENCH_UP_STATE", state.c_str(), 1);
}

// Waits until `out_file` holds the "dashboard: URL" line; the URL ("" on timeout).
std::string waitUrl(const fs::path& out_file, std::chrono::seconds timeout = std::chrono::seconds(20)) {
  const std::regex re("dashboard: (http://[^\\s]+)");
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    std::smatch m;
    const std::string out = readFile(out_file);
    if (std::regex_search(out, m, re)) return m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

int portOf(const std::string& url) {
  std::smatch m;
  std::regex_search(url, m, std::regex(":([0-9]+)/"));
  return m.empty() ? -1 : std::stoi(m[1]);
}

// The first integer after `"key":` in a compact JSON text, -1 if none.
long long jsonInt(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\":(-?[0-9]+)"))) return -1;
  return std::stoll(m[1]);
}

// "alive" of `service` in a /api/state text ("" if absent).
std::string aliveOf(const std::string& json, const std::string& service) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"name\":\"" + service + "\",\"alive\":(true|false)"))) return "";
  return m[1];
}

// A bench kept up by `scvbench up --dashboard 127.0.0.1:0`, stopped (and collected) at the end.
struct UpBench {
  fs::path out;
  pid_t pid = -1;
  std::string url;
  int port = -1;
  // SCHED_FIFO for the bench (root, as the tests run): headless Chromium beside it takes a core,
  // and at SCHED_OTHER its late commands perturbed the loop until the plant diverged
  explicit UpBench(const std::string& name, const std::vector<std::string>& extra = {}) {
    privateState(name);
    out = freshDir(kRoot, name);
    fs::remove(out.string() + ".out");  // waitUrl must not read a URL of an earlier run
    std::vector<std::string> args = {"up",          (kScenarioDir / "hil-step.yaml").string(),
                                     "--domain",    std::to_string(kDomain),
                                     "--out",       out.string(),
                                     "--max-s",     "60",
                                     "--set",       "mpc.controller=baseline",
                                     "--set",       "reference.amplitude_m=0",
                                     "--set",       "bench.realtime_priority=50",
                                     "--dashboard", "127.0.0.1:0"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid = startScvbench(args, out.string() + ".err", out.string() + ".out");
    url = waitUrl(out.string() + ".out");
    port = portOf(url);
  }
  ~UpBench() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      waitExit(pid);
    }
  }
  // Waits until /api/state says the dashboard reads the bench's samples and has the ledger from its
  // start (run_started reaches a late reader as the events topic's TRANSIENT_LOCAL history); its text.
  std::string waitData(std::chrono::seconds timeout = std::chrono::seconds(30)) {
    httplib::Client c("127.0.0.1", port);
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::string last;
    while (std::chrono::steady_clock::now() < end) {
      if (auto r = c.Get("/api/state"); r && r->status == 200) {
        last = r->body;
        if (jsonInt(last, "truth") > 50 && aliveOf(last, "mpc") == "true" &&
            last.find("\"kind\":\"run_started\"") != std::string::npos)
          return last;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return last;
  }
  int stop() {
    const int code = waitExit(pid);
    pid = -1;
    return code;
  }
};

// Headless Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe: Chromium
// reads NUL-terminated JSON commands on fd 3 and answers on fd 4). Not --dump-dom: that dumps at
// the load event, before the event stream has brought anything, and --virtual-time-budget never
// ends while a stream is open. The pipe lets the test read the live DOM whenever it wants and
// click the page's own buttons.
class Browser {
 public:
  explicit Browser(const std::string& url) {
    if (::access(SCV_CHROMIUM, X_OK) != 0)
      throw std::runtime_error(std::string(SCV_CHROMIUM) +
                               " is missing: the page tests need Debian's chromium (deploy/install-deps.sh)");
    profile_ = kRoot / "chromium-profile";
    fs::remove_all(profile_);
    int to_chrome[2], from_chrome[2];
    if (::pipe(to_chrome) != 0 || ::pipe(from_chrome) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(to_chrome[0], 3);
      ::dup2(from_chrome[1], 4);
      if (FILE* f = std::fopen((kRoot / "chromium.err").c_str(), "w")) ::dup2(fileno(f), STDERR_FILENO);
      const std::string dir = "--user-data-dir=" + profile_.string();
      ::execl(SCV_CHROMIUM, SCV_CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
              "--window-size=1280,1300", "--remote-debugging-pipe", dir.c_str(), "about:blank", nullptr);
      ::_exit(127);
    }
    ::close(to_chrome[0]);
    ::close(from_chrome[1]);
    out_ = to_chrome[1];
    in_ = from_chrome[0];
    const std::string target = call("Target.createTarget", "{\"url\":\"" + url + "\"}");
    std::smatch m;
    if (!std::regex_search(target, m, std::regex("\"targetId\":\"([^\"]+)\"")))
      throw std::runtime_error("no target: " + target);
    const std::string att =
        call("Target.attachToTarget", "{\"targetId\":\"" + std::string(m[1]) + "\",\"flatten\":true}");
    if (!std::regex_search(att, m, std::regex("\"sessionId\":\"([^\"]+)\"")))
      throw std::runtime_error("no session: " + att);
    session_ = m[1];
  }
  ~Browser() {
    ::close(out_);
    ::close(in_);
    ::kill(pid_, SIGTERM);
    waitExit(pid_);
    fs::remove_all(profile_);
  }
  // The value of a JavaScript expression in the page, as a string.
  std::string eval(const std::string& js) {
    const std::string r =
        call("Runtime.evaluate", "{\"expression\":" + jsonString(js) + ",\"returnByValue\":true}", true);
    return stringField(r, "value");
  }
  // A PNG of the page to `path`.
  void screenshot(const fs::path& path) {
    const std::string r = call("Page.captureScreenshot", "{\"format\":\"png\"}", true);
    const std::string data = stringField(r, "data");
    ASSERT_FALSE(data.empty()) << r.substr(0, 300);
    std::ofstream(path, std::ios::binary) << base64Decode(data);
  }

 private:
  std::string call(const std::string& method, const std::string& params, bool in_session = false) {
    const int id = ++next_id_;
    std::string msg = "{\"id\":" + std::to_string(id) +
                      (in_session ? ",\"sessionId\":\"" + session_ + "\"" : std::string()) + ",\"method\":\"" + method +
                      "\",\"params\":" + params + "}";
    msg.push_back('\0');
    if (::write(out_, msg.data(), msg.size()) != static_cast<ssize_t>(msg.size())) throw std::runtime_error("write");
    const std::string want = "{\"id\":" + std::to_string(id) + ",";
    for (;;) {  // events and other answers are skipped
      std::string reply;
      char c;
      while (::read(in_, &c, 1) == 1 && c != '\0') reply.push_back(c);
      if (reply.empty()) throw std::runtime_error("chromium closed the pipe");
      if (reply.rfind(want, 0) == 0) return reply;
    }
  }
  // The JSON string value of the first "key" in `json`, unescaped ("" if none). By hand: std::regex
  // recurses per character and overflows the stack on a DOM or a screenshot.
  static std::string stringField(const std::string& json, const std::string& key) {
    const std::string k = "\"" + key + "\":\"";
    const auto at = json.find(k);
    if (at == std::string::npos) return "";
    size_t end = at + k.size();
    while (end < json.size() && json[end] != '"') end += json[end] == '\\' ? 2 : 1;
    return unescape(json.substr(at + k.size(), end - at - k.size()));
  }
  static std::string jsonString(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') o += '\\';
      o += c == '\n' ? ' ' : c;
    }
    return o + "\"";
  }
  static std::string unescape(const std::string& s) {
    std::string o;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] != '\\' || i + 1 == s.size()) {
        o += s[i];
        continue;
      }
      const char e = s[++i];
      if (e == 'n')
        o += '\n';
      else if (e == 't')
        o += '\t';
      else if (e == 'u' && i + 4 < s.size()) {
        const int cp = std::stoi(s.substr(i + 1, 4), nullptr, 16);
        i += 4;
        if (cp < 0x80)
          o += static_cast<char>(cp);
        else if (cp < 0x800)
          o += {static_cast<char>(0xC0 | (cp >> 6)), static_cast<char>(0x80 | (cp & 0x3F))};
        else
          o += {static_cast<char>(0xE0 | (cp >> 12)), static_cast<char>(0x80 | ((cp >> 6) & 0x3F)),
                static_cast<char>(0x80 | (cp & 0x3F))};
      } else
        o += e;
    }
    return o;
  }
  static std::string base64Decode(const std::string& in) {
    static const std::string chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    int val = 0, bits = -8;
    for (char c : in) {
      const auto p = chars.find(c);
      if (p == std::string::npos) break;  // '=' padding
      val = (val << 6) + static_cast<int>(p);
      bits += 6;
      if (bits >= 0) {
        out.push_back(static_cast<char>((val >> bits) & 0xFF));
        bits -= 8;
      }
    }
    return out;
  }
  fs::path profile_;
  pid_t pid_ = -1;
  int out_ = -1, in_ = -1;
  int next_id_ = 0;
  std::string session_;
};

// Waits until `js` (a boolean expression) is true in the page; false on timeout.
bool waitPage(Browser& b, const std::string& js, std::chrono::seconds timeout = std::chrono::seconds(40)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (b.eval("String(" + js + ")") == "true") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return false;
}

// The text of the element with id `id` in the page ("" if none).
std::string text(Browser& page, const std::string& id) {
  return page.eval("(document.getElementById('" + id + "') || {}).textContent || ''");
}
// The page's verdict on `service`: its element's data-alive ("up" / "down"; "" if none).
std::string dataAlive(Browser& page, const std::string& service) {
  return page.eval("(document.getElementById('svc-" + service + "') || {dataset: {}}).dataset.alive || ''");
}

TEST(DashboardHttp, StateStreamInjectAndStopOnARealBench) {
  UpBench b("http");
  ASSERT_GT(b.port, 0) << readFile(b.out.string() + ".err");
  EXPECT_EQ(b.url, "http://127.0.0.1:" + std::to_string(b.port) + "/");  // loopback: no token

  const std::string state = b.waitData();
  EXPECT_GT(jsonInt(state, "truth"), 50) << state;
  EXPECT_NE(state.find("\"attached\":true,\"domain\":199"), std::string::npos) << state;
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"})
    EXPECT_EQ(aliveOf(state, s), "true") << s;
  EXPECT_NE(state.find("\"kind\":\"run_started\""), std::string::npos) << state;  // the ledger so far
  EXPECT_NE(state.find("\"travel_limit\":true"), std::string::npos) << state;     // hil-step's servo

  // the stream: messages of the newest values, bench time moving on between them
  httplib::Client c("127.0.0.1", b.port);
  std::string stream;
  auto r = c.Get("/events", [&](const char* data, size_t n) {
    stream.append(data, n);
    size_t messages = 0;
    for (size_t p = stream.find("data: "); p != std::string::npos; p = stream.find("data: ", p + 1)) ++messages;
    return messages < 12;  // about half a second at 25 Hz
  });
  std::vector<double> t;
  std::smatch m;
  for (auto it = stream.cbegin();
       std::regex_search(it, stream.cend(), m, std::regex("\"truth\":\\{\"t_s\":([0-9.e+-]+)")); it = m.suffix().first)
    t.push_back(std::stod(m[1]));
  ASSERT_GE(t.size(), 12u) << stream.substr(0, 500);
  EXPECT_EQ(stream.rfind("retry: 1000", 0), 0u);
  EXPECT_GT(t.back(), t.front());
  // decimated: 11 intervals at 25 Hz span about 0.44 s of bench time, not 11 ticks (0.088 s)
  EXPECT_GT(t.back() - t.front(), 0.25);

  // a fault through the page's endpoint, as `scvbench inject` would send it
  auto inj = c.Post("/api/inject", "kind=sensor.bias&target=z&id=dash-bias&for=0.3&params=offset%3D0.2",
                    "application/x-www-form-urlencoded");
  ASSERT_TRUE(inj);
  EXPECT_EQ(inj->status, 200) << inj->body;
  EXPECT_NE(inj->body.find("\"message\":\"dash-bias\""), std::string::npos) << inj->body;
  auto bad = c.Post("/api/inject", "kind=sensor.wobble&target=z", "application/x-www-form-urlencoded");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("sensor.wobble"), std::string::npos) << bad->body;  // the parser's message

  // the ledger the page shows fills with the fault's own events
  std::string after;
  for (int i = 0; i < 100; ++i) {
    after = c.Get("/api/state")->body;
    if (after.find("\"kind\":\"fault_injected\"") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_NE(after.find("\"kind\":\"fault_injected\""), std::string::npos) << after;
  EXPECT_NE(after.find("\"action\":\"inject\",\"id\":\"dash-bias\""), std::string::npos) << after;

  auto stop = c.Post("/api/stop", "", "application/x-www-form-urlencoded");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 200) << stop->body;
  EXPECT_EQ(b.stop(), 0) << readFile(b.out.string() + ".err");
  const std::string summary = readFile(b.out / "summary.json");
  const std::string fault = faultEntry(summary, "dash-bias");
  ASSERT_FALSE(fault.empty()) << summary.substr(0, 2000);
  EXPECT_EQ(jsonField(fault, "kind"), "\"sensor.bias\"");
  EXPECT_EQ(jsonField(fault, "origin"), "\"live\"");
  EXPECT_NE(jsonField(fault, "injected_at_s"), "null");
  EXPECT_EQ(jsonField(summary, "completed"), "true");
}

TEST(DashboardHttp, SecuredBenchIsWatchedAndCommandedAsItsOperator) {
  const fs::path keys = kRoot / "keys";
  fs::remove_all(keys);
  const ProcResult init = scvbench({"security", "init", keys.string()}, kRoot / "keys.err");
  ASSERT_EQ(init.code, 0) << init.err;
  UpBench b("secured", {"--set", "bench.security.dir=" + keys.string()});
  ASSERT_GT(b.port, 0) << readFile(b.out.string() + ".err");
  // every topic the page shows reaches the dashboard through the operator's permissions
  const std::string state = b.waitData();
  EXPECT_GT(jsonInt(state, "truth"), 50) << state;
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"})
    EXPECT_EQ(aliveOf(state, s), "true") << s;
  httplib::Client c("127.0.0.1", b.port);
  auto r =
      c.Post("/api/inject", "kind=sensor.nan&target=theta&id=sec-nan&for=0.2", "application/x-www-form-urlencoded");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  r = c.Post("/api/stop", "", "application/x-www-form-urlencoded");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(b.stop(), 0) << readFile(b.out.string() + ".err");
  const std::string e = faultEntry(readFile(b.out / "summary.json"), "sec-nan");
  EXPECT_FALSE(e.empty()) << readFile(b.out / "summary.json");
  fs::remove_all(keys);
}

TEST(DashboardHttp, OffLoopbackEveryRequestNeedsTheToken) {
  privateState("token");
  const fs::path out = kRoot / "token.out";
  fs::remove(out);  // waitUrl must not read a URL of an earlier run
  const pid_t pid = startScvbench({"dashboard", "--domain", std::to_string(kDomain), "--listen", "0.0.0.0:0"},
                                  kRoot / "token.err", out);
  // stopped however the test ends (an ASSERT returns early)
  std::shared_ptr<void> guard(nullptr, [pid](void*) {
    if (::kill(pid, SIGTERM) == 0) waitExit(pid);
  });
  const std::string url = waitUrl(out);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(url, m, std::regex("\\?token=([0-9a-f]{32})$"))) << url;
  const std::string token = m[1];
  httplib::Client c("127.0.0.1", portOf(url));
  for (const char* path : {"/", "/dashboard.js", "/api/state", "/events"}) {
    auto r = c.Get(path);
    ASSERT_TRUE(r) << path << ": " << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 403) << path;
    auto wrong = c.Get(std::string(path) + "?token=0123");
    EXPECT_EQ(wrong->status, 403) << path;
  }
  for (const char* path : {"/api/inject", "/api/clear", "/api/stop"}) {
    auto r = c.Post(path, "", "application/x-www-form-urlencoded");
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 403) << path;
  }
  auto q = c.Get("/api/state?token=" + token);
  EXPECT_EQ(q->status, 200);
  EXPECT_NE(q->body.find("\"attached\":true,\"domain\":199"), std::string::npos) << q->body;
  auto h = c.Get("/", {{"X-Scv-Token", token}});
  EXPECT_EQ(h->status, 200);
  EXPECT_NE(h->body.find("id=\"services\""), std::string::npos);
  // with the token, stop answers: no bench of the state file is on this domain
  auto s = c.Post("/api/stop", {{"X-Scv-Token", token}}, "", "application/x-www-form-urlencoded");
  EXPECT_EQ(s->status, 409) << s->body;
  ::kill(pid, SIGTERM);
  EXPECT_EQ(waitExit(pid), 0);  // SIGTERM is its normal end
}

TEST(DashboardHttp, BadListenAddressesAreBadInput) {
  privateState("bad");
  for (const char* listen : {"127.0.0.1:99999", "localhost:8080", "127.0.0.1", "127.0.0.1:80x"}) {
    auto r = scvbench({"dashboard", "--domain", std::to_string(kDomain), "--listen", listen}, kRoot / "bad.err");
    EXPECT_EQ(r.code, 2) << listen;
    EXPECT_NE(r.err.find("--listen"), std::string::npos) << r.err;
  }
  auto d = scvbench({"dashboard", "--domain", "x"}, kRoot / "bad.err");
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("--domain"), std::string::npos) << d.err;
  auto up = scvbench({"up", (kScenarioDir / "step.yaml").string(), "--dashboard", "1.2.3:8080"}, kRoot / "bad.err");
  EXPECT_EQ(up.code, 2);
  EXPECT_NE(up.err.find("--dashboard"), std::string::npos) << up.err;
}

TEST(DashboardPage, ShowsLiveDataInjectsFromItsFormAndShowsAKilledServiceAsDown) {
  UpBench b("page");
  ASSERT_GT(b.port, 0) << readFile(b.out.string() + ".err");
  ASSERT_GT(jsonInt(b.waitData(), "truth"), 50);

  Browser page(b.url);
  // the page's own counters: it received stream messages carrying truth samples
  ASSERT_TRUE(waitPage(page, "Number(document.getElementById('samples').textContent) > 10"))
      << text(page, "conn") << " " << text(page, "samples");
  std::ofstream(kRoot / "page.dom.html") << page.eval("document.documentElement.outerHTML");
  EXPECT_GT(std::atoi(text(page, "truth-count").c_str()), 50);
  EXPECT_EQ(text(page, "conn"), "connected");
  EXPECT_EQ(text(page, "bench"), "running");
  EXPECT_NE(text(page, "z"), "-");
  EXPECT_NE(text(page, "ctrl-status"), "-");
  EXPECT_GT(std::atoi(text(page, "ledger-count").c_str()), 0);  // run_started at least
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"})
    EXPECT_EQ(dataAlive(page, s), "up") << s;
  page.screenshot(kRoot / "page.png");
  EXPECT_GT(fs::file_size(kRoot / "page.png"), 20000u);  // the plots drawn, not a blank page

  // a fault from the page's form: its fields filled and its button clicked, as a user would
  page.eval(
      "document.getElementById('f-kind').value = 'sensor.bias';"
      "document.getElementById('f-target').value = 'z';"
      "document.getElementById('f-id').value = 'page-bias';"
      "document.getElementById('f-for').value = '0.3';"
      "document.getElementById('f-params').value = 'offset=0.1';"
      "document.getElementById('btn-inject').click(); ''");
  EXPECT_TRUE(waitPage(page, "document.getElementById('msg').textContent === 'ok: page-bias'"))
      << page.eval("document.getElementById('msg').textContent");
  EXPECT_TRUE(
      waitPage(page, "document.getElementById('ledger').textContent.includes('inject sensor.bias z (id page-bias)')"));

  // kill the sensor emulator (a live process fault, restarted after 30 s) from the form too
  page.eval(
      "document.getElementById('f-kind').value = 'process.kill';"
      "document.getElementById('f-target').value = 'sensor-emulator';"
      "document.getElementById('f-id').value = 'page-kill';"
      "document.getElementById('f-for').value = '30';"
      "document.getElementById('f-params').value = '';"
      "document.getElementById('btn-inject').click(); ''");
  ASSERT_TRUE(waitPage(page, "document.getElementById('svc-sensor-emulator').dataset.alive === 'down'"))
      << page.eval("document.getElementById('services').textContent") << " / "
      << page.eval("document.getElementById('msg').textContent");
  std::ofstream(kRoot / "page-killed.dom.html") << page.eval("document.documentElement.outerHTML");
  for (const char* s : {"plant", "mpc", "actuator-gateway"}) EXPECT_EQ(dataAlive(page, s), "up") << s;
  EXPECT_EQ(page.eval("document.getElementById('svc-sensor-emulator').className"), "svc down");  // drawn red
  page.screenshot(kRoot / "page-killed.png");

  // with the emulator down the form still commands the services that are up (the dashboard does
  // not wait for the reader of a service it shows down)
  EXPECT_TRUE(waitPage(page, "document.getElementById('msg').textContent === 'ok: page-kill'"))
      << page.eval("document.getElementById('msg').textContent");
  page.eval(
      "document.getElementById('f-kind').value = 'actuator.stuck';"
      "document.getElementById('f-target').value = 'fin';"
      "document.getElementById('f-id').value = 'page-after-kill';"
      "document.getElementById('f-for').value = '0.2';"
      "document.getElementById('f-params').value = '';"
      "document.getElementById('btn-inject').click(); ''");
  EXPECT_TRUE(waitPage(page, "document.getElementById('msg').textContent === 'ok: page-after-kill'"))
      << page.eval("document.getElementById('msg').textContent");

  // the stop button (its confirm() answered yes)
  page.eval("window.confirm = () => true; document.getElementById('btn-stop').click(); ''");
  EXPECT_EQ(b.stop(), 0) << readFile(b.out.string() + ".err");
  const std::string summary = readFile(b.out / "summary.json");
  const std::string bias = faultEntry(summary, "page-bias");
  ASSERT_FALSE(bias.empty()) << summary.substr(0, 2000);
  EXPECT_NE(jsonField(bias, "injected_at_s"), "null");
  const std::string kill = faultEntry(summary, "page-kill");
  ASSERT_FALSE(kill.empty());
  EXPECT_EQ(jsonField(kill, "kind"), "\"process.kill\"");
  const std::string after = faultEntry(summary, "page-after-kill");
  ASSERT_FALSE(after.empty()) << summary.substr(0, 2000);
  EXPECT_NE(jsonField(after, "injected_at_s"), "null") << after;
  EXPECT_EQ(jsonField(summary, "completed"), "true");
}

}  // namespace

namespace {

using namespace scv::test;

TEST(DashboardPage, ReconnectsWhenTheServerRestarts) {
  UpBench b("reconnect");
  ASSERT_GT(b.port, 0) << readFile(b.out.string() + ".err");
  ASSERT_GT(jsonInt(b.waitData(), "truth"), 50);
  // a second server attached to the same bench, the one the page reads and that is restarted
  auto startDashboard = [&](const std::string& listen, const std::string& name) {
    const fs::path out = kRoot / (name + ".out");
    fs::remove(out);
    const pid_t pid = startScvbench({"dashboard", "--listen", listen}, kRoot / (name + ".err"), out);
    return std::make_pair(pid, waitUrl(out));
  };
  auto [first, url] = startDashboard("127.0.0.1:0", "reconnect-1");
  ASSERT_FALSE(url.empty());
  std::shared_ptr<void> stop_first(nullptr, [pid = first](void*) {
    if (::kill(pid, SIGTERM) == 0) waitExit(pid);
  });
  Browser page(url);
  ASSERT_TRUE(waitPage(page, "Number(document.getElementById('samples').textContent) > 10"));

  ::kill(first, SIGTERM);
  EXPECT_EQ(waitExit(first), 0);
  EXPECT_TRUE(waitPage(page, "document.getElementById('conn').textContent === 'reconnecting'"));
  const int before = std::atoi(text(page, "samples").c_str());

  auto [second, url2] = startDashboard("127.0.0.1:" + std::to_string(portOf(url)), "reconnect-2");
  ASSERT_EQ(url2, url);
  std::shared_ptr<void> stop_second(nullptr, [pid = second](void*) {
    if (::kill(pid, SIGTERM) == 0) waitExit(pid);
  });
  EXPECT_TRUE(waitPage(page, "document.getElementById('conn').textContent === 'connected'"));
  EXPECT_TRUE(
      waitPage(page, "Number(document.getElementById('samples').textContent) > " + std::to_string(before + 10)));
  EXPECT_EQ(dataAlive(page, "mpc"), "up");

  httplib::Client c("127.0.0.1", b.port);
  ASSERT_EQ(c.Post("/api/stop", "", "application/x-www-form-urlencoded")->status, 200);
  EXPECT_EQ(b.stop(), 0);
}

}  // namespace
