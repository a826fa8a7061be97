// mvpctl view: the live web viewer (docs/viewer.md). Subscribes to the rig's pose, skeleton,
// status and preview topics (viewer::ViewerHub) and serves the page (viewer/web, with its
// vendored three.js), the scene document and the stream through mvpd::http:
//
//   GET /                  the page (static files from the asset folder)
//   GET /scene.json        cameras (K, distortion, R, t, centre) and capture volume, in mm
//   GET /snapshot.json     skeleton, latest status and preview messages (on (re)connection)
//   GET /events            Server-Sent Events: one JSON message per frame/skeleton/status/preview
//   GET /preview/<camera>.jpg   the camera's latest preview image
//   GET /stats.json        the viewer's own counters (DDS samples, stream clients and drops)
//
// The DDS side never waits for a browser: the hub's thread only enqueues into the stream's
// bounded per-client queues (drop-oldest, counted); a client that stops reading is disconnected
// by the server after request_timeout_ms.
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "mvpd/cli/rig.hpp"
#include "mvpd/cli/stop.hpp"
#include "mvpd/http/server.hpp"
#include "mvpd/transport/options.hpp"
#include "mvpd/viewer/hub.hpp"
#include "mvpd/viewer/scene.hpp"

namespace mvpd::cli {
namespace {

namespace fs = std::filesystem;

struct ViewArgs {
  std::string config_file;
  std::string listen = "127.0.0.1:8080";
  std::string assets;
  bool loopback = false;
  std::string xml;
  std::size_t queue_events = 256;
};

// The page's folder: --assets, else the installed share/mvpd/viewer beside the executable's
// bin/, else the build tree's viewer/web (MVPD_VIEWER_BUILD_DIR, compiled in).
std::string find_assets(const std::string& flag) {
  auto has_page = [](const fs::path& dir) {
    std::error_code ec;
    return fs::is_regular_file(dir / "index.html", ec) &&
           fs::is_regular_file(dir / "vendor" / "three.module.js", ec);
  };
  if (!flag.empty()) {
    if (!has_page(flag))
      fail(kExitBadInput,
           "--assets " + flag +
               ": not a viewer asset folder (index.html and vendor/three.module.js)");
    return fs::absolute(flag).lexically_normal().string();
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "mvpd" / "viewer";
    if (has_page(installed)) return installed.string();
  }
#ifdef MVPD_VIEWER_BUILD_DIR
  if (has_page(MVPD_VIEWER_BUILD_DIR)) return MVPD_VIEWER_BUILD_DIR;
#endif
  fail(kExitFailure,
       "view: the viewer's page is not installed (no share/mvpd/viewer beside the executable); "
       "give --assets DIR");
}

void run_view(const ViewArgs& a) {
  const config::RigConfig rig = load_rig_or_fail(a.config_file, "--config");
  transport::Options options = rig.transport;
  if (!a.xml.empty()) {
    options.cyclonedds_xml = a.xml;
  } else if (a.loopback) {
    options.cyclonedds_xml = transport::kLoopbackXml;
  }
  if (auto st = transport::validate(options); !st.ok()) fail(kExitBadInput, st.error().message);
  if (a.queue_events < 1 || a.queue_events > 100000)
    fail(kExitBadInput, "--queue-events must be in 1..100000");
  auto volume = viewer::capture_volume(rig);
  if (!volume.ok()) fail(volume.error(), a.config_file + ": capture volume: ");
  const std::string scene = viewer::scene_json(rig, *volume);
  const std::string assets = find_assets(a.assets);

  // Signals blocked before any thread (the HTTP server's, DDS's) exists.
  auto signals = SignalStop::start();
  if (!signals.ok()) fail(signals.error());
  StopToken& stop = (*signals)->token();

  http::HttpOptions ho;
  ho.listen = a.listen;
  ho.static_dir = assets;
  http::HttpServer server(ho);
  // Filled once the hub exists; the routes that read it answer 503 before.
  std::atomic<viewer::ViewerHub*> hub_ptr{nullptr};
  server.get("/scene.json", [&scene](const http::Request&) {
    return http::Response{200, "application/json", scene, {{"Cache-Control", "no-store"}}};
  });
  server.get("/snapshot.json", [&hub_ptr](const http::Request&) {
    viewer::ViewerHub* hub = hub_ptr.load();
    if (!hub) return http::Response{503, "text/plain; charset=utf-8", "starting\n", {}};
    return http::Response{
        200, "application/json", hub->snapshot_json(), {{"Cache-Control", "no-store"}}};
  });
  for (const auto& cam : rig.cameras) {
    const std::string name = cam.name;
    server.get("/preview/" + name + ".jpg", [&hub_ptr, name](const http::Request&) {
      viewer::ViewerHub* hub = hub_ptr.load();
      auto jpeg = hub ? hub->latest_preview(name) : std::nullopt;
      if (!jpeg)
        return http::Response{
            404, "text/plain; charset=utf-8", "no preview of " + name + " yet\n", {}};
      return http::Response{200,
                            "image/jpeg",
                            std::string(jpeg->begin(), jpeg->end()),
                            {{"Cache-Control", "no-store"}}};
    });
  }
  http::StreamOptions so;
  so.queue_events = a.queue_events;
  http::EventStream& events = server.stream("/events", so);
  server.get("/stats.json", [&hub_ptr, &events](const http::Request&) {
    nlohmann::json j;
    if (viewer::ViewerHub* hub = hub_ptr.load()) {
      const viewer::HubCounters c = hub->counters();
      j["dds"] = {{"frames", c.frames},     {"skeletons", c.skeletons},
                  {"statuses", c.statuses}, {"previews", c.previews},
                  {"rejected", c.rejected}, {"persons_last", c.persons_last}};
    }
    const http::StreamCounters s = events.counters();
    j["stream"] = {{"clients", s.clients},
                   {"clients_accepted", s.clients_accepted},
                   {"clients_refused", s.clients_refused},
                   {"clients_dropped", s.clients_dropped},
                   {"events_broadcast", s.events_broadcast},
                   {"events_dropped", s.events_dropped}};
    return http::Response{200, "application/json", j.dump(), {{"Cache-Control", "no-store"}}};
  });
  if (auto st = server.start(); !st.ok()) fail(st.error(), "view: --listen " + a.listen + ": ");

  // The sink only enqueues (EventStream::broadcast never waits for a client).
  auto hub = viewer::ViewerHub::create(
      options, [&events](const std::string& message) { events.broadcast("", message); });
  if (!hub.ok()) fail(hub.error());
  hub_ptr.store(hub->get());

  const std::string host = a.listen.substr(0, a.listen.rfind(':'));
  std::fprintf(stderr,
               "mvpctl view: rig '%s', %zu cameras, topics %s on domain %d; open "
               "http://%s:%d/ (Ctrl-C stops)\n",
               rig.name.c_str(), rig.cameras.size(),
               transport::dds_topic_name(options, options.pose_topic).c_str(), options.domain,
               host.c_str(), server.port());
  stop.wait();
  hub_ptr.store(nullptr);
  hub->reset();  // joins the DDS thread before the server (and its stream) goes
  server.stop();
}

}  // namespace

void add_view_commands(CLI::App& app) {
  static ViewArgs args;
  CLI::App* cmd = app.add_subcommand("view", describe("view"));
  cmd->add_option("--config", args.config_file, "rig YAML file (cameras, topics, preview)")
      ->required();
  cmd->add_option("--listen", args.listen,
                  "HOST:PORT to serve the page on (default 127.0.0.1:8080; port 0: any free "
                  "port; another host than loopback exposes the page to that network)");
  cmd->add_option("--assets", args.assets, "the page's folder (default: the installed one)");
  cmd->add_flag("--loopback", args.loopback,
                "keep DDS traffic on 127.0.0.1 (unicast discovery), unless --cyclonedds-xml");
  cmd->add_option("--cyclonedds-xml", args.xml, "Cyclone DDS configuration: inline XML or a file");
  cmd->add_option("--queue-events", args.queue_events,
                  "messages queued per browser before the oldest are dropped (default 256)");
  cmd->callback([] { run_view(args); });
}

}  // namespace mvpd::cli
