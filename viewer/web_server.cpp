// SPDX-License-Identifier: MIT
#include "web_server.hpp"

#define ASIO_STANDALONE
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <spdlog/spdlog.h>

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "lpz/version.hpp"

namespace lpz::viewer {

void Backend::replay_command(const json& message, Clock::time_point) {
  throw std::invalid_argument("'" + message.value("type", std::string()) +
                              "' needs a replay: start the viewer with --replay FILE");
}

void Backend::set_param(const std::string&, const std::string&, double, std::function<void(bool, std::string)> done) {
  done(false, "this viewer has no parameter service (a replay cannot change parameters)");
}

namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;
using Message = websocketpp::config::asio::message_type;

std::string content_type(const std::string& path) {
  static const std::map<std::string, std::string> types{
      {".html", "text/html; charset=utf-8"}, {".js", "application/javascript"}, {".mjs", "application/javascript"},
      {".css", "text/css"},                  {".json", "application/json"},     {".png", "image/png"},
      {".svg", "image/svg+xml"},             {".ico", "image/x-icon"}};
  const auto dot = path.rfind('.');
  if (dot != std::string::npos) {
    auto it = types.find(path.substr(dot));
    if (it != types.end()) return it->second;
  }
  return "application/octet-stream";
}

bool read_file(const std::string& path, std::string& body) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  body = s.str();
  return true;
}

struct Client {
  ClientCursor cursor;
  std::map<std::string, Subscription> subscriptions;
  Backend::Clock::time_point last_status{};
  Backend::Clock::time_point busy_since{};  // when its socket last started to lag; epoch when not lagging
};

}  // namespace

class WebServer::Impl {
 public:
  Impl(ServerOptions options, SceneModel& model, Backend& backend)
      : options_(std::move(options)), model_(model), backend_(backend), timer_(io_) {
    server_.clear_access_channels(websocketpp::log::alevel::all);
    server_.clear_error_channels(websocketpp::log::elevel::all);
    server_.init_asio(&io_);
    server_.set_reuse_addr(true);
    server_.set_validate_handler([this](Handle h) { return server_.get_con_from_hdl(h)->get_resource() == "/ws"; });
    server_.set_http_handler([this](Handle h) { serve_http(h); });
    server_.set_open_handler([this](Handle h) { open(h); });
    server_.set_close_handler([this](Handle h) { close(h); });
    server_.set_fail_handler([this](Handle h) { close(h); });
    server_.set_message_handler([this](Handle h, Server::message_ptr m) { receive(h, m->get_payload()); });
  }

  void listen() {
    asio::error_code ec;
    const auto address = asio::ip::make_address(options_.listen, ec);
    if (ec) throw std::runtime_error("--listen " + options_.listen + ": not an IP address (" + ec.message() + ")");
    server_.listen(asio::ip::tcp::endpoint(address, options_.port), ec);
    if (ec)
      throw std::runtime_error("cannot listen on " + options_.listen + ":" + std::to_string(options_.port) + ": " +
                               ec.message() +
                               (ec == asio::error::address_in_use ? " (another viewer? choose a port with --port)" : ""));
    server_.start_accept(ec);
    if (ec) throw std::runtime_error("cannot accept connections: " + ec.message());
  }

  uint16_t port() const {
    asio::error_code ec;
    auto endpoint = const_cast<Server&>(server_).get_local_endpoint(ec);
    return ec ? 0 : endpoint.port();
  }

  void run() {
    schedule();
    io_.run();
  }

  void stop() {
    asio::post(io_, [this] {
      asio::error_code ec;
      server_.stop_listening(ec);
      timer_.cancel();
      for (auto& [h, c] : clients_) server_.close(h, websocketpp::close::status::going_away, "viewer stops", ec);
      io_.stop();
    });
  }

 private:
  void serve_http(Handle h) {
    auto con = server_.get_con_from_hdl(h);
    std::string resource = con->get_resource();
    resource = resource.substr(0, resource.find('?'));
    std::string file;
    if (resource == "/" || resource == "/index.html") file = options_.web_dir + "/index.html";
    else if (resource.rfind("/static/", 0) == 0) file = options_.web_dir + "/" + resource.substr(8);
    else if (resource.rfind("/three/", 0) == 0) file = options_.three_dir + "/" + resource.substr(7);
    std::string body;
    if (file.empty() || resource.find("..") != std::string::npos || !read_file(file, body)) {
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain");
      con->set_body("not found: " + resource + "\n");
      return;
    }
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", content_type(file));
    con->append_header("Cache-Control", "no-cache");
    con->set_body(std::move(body));
  }

  void open(Handle h) {
    clients_.emplace(h, Client{});
    model_.set_client_count(static_cast<int>(clients_.size()));
    json hello = {{"type", "hello"},
                  {"mode", backend_.mode()},
                  {"control", options_.control},
                  {"version", std::string(lpz::version())},
                  {"experiment", options_.experiment}};
    hello.update(backend_.hello_fields());
    send(h, hello.dump());
    serve(h, clients_.at(h), Backend::Clock::now());  // the scene at once, not a round later
  }

  void close(Handle h) {
    auto it = clients_.find(h);
    if (it == clients_.end()) return;
    for (const auto& [id, sub] : it->second.subscriptions) model_.add_interest(sub.source, -1);
    clients_.erase(it);
    model_.set_client_count(static_cast<int>(clients_.size()));
  }

  bool send(Handle h, const std::string& text) {
    websocketpp::lib::error_code ec;
    server_.send(h, text, websocketpp::frame::opcode::text, ec);
    return !ec;
  }

  // The newest frame if `client` has not had it, after the announcements it needs (the owner
  // table the frame's indices refer to may have grown since the client was last served).
  void send_frame(Handle h, Client& client) {
    auto frame = model_.frame_since(client.cursor.frame);
    if (!frame) return;
    for (const auto& text : model_.announcements_since(client.cursor.announcements)) send(h, text);
    websocketpp::lib::error_code ec;
    server_.send(h, frame_message(frame), ec);
  }

  // One WebSocket message per frame, framed once and queued as it is on every client's
  // connection: no copy per client.
  Server::message_ptr frame_message(const std::shared_ptr<const std::string>& frame) {
    if (frame != framed_) {
      namespace wsframe = websocketpp::frame;
      auto message = std::make_shared<Message>(Message::con_msg_man_ptr(),
                                                            wsframe::opcode::binary, 0);
      message->set_header(wsframe::prepare_header(wsframe::basic_header(wsframe::opcode::binary, frame->size(), true, false),
                                                  wsframe::extended_header(frame->size())));
      message->set_payload(*frame);
      message->set_prepared(true);
      framed_ = frame;
      frame_message_ = std::move(message);
    }
    return frame_message_;
  }

  void reply(Handle h, const json& message, bool ok, const std::string& text) {
    json r = {{"type", "reply"}, {"ok", ok}, {"message", text}};
    if (message.contains("seq")) r["seq"] = message["seq"];
    send(h, r.dump());
  }

  void receive(Handle h, const std::string& payload) {
    auto it = clients_.find(h);
    if (it == clients_.end()) return;
    Client& client = it->second;
    json message;
    try {
      message = json::parse(payload);
      if (!message.is_object() || !message.contains("type") || !message["type"].is_string())
        throw std::invalid_argument("a message is a JSON object with a string \"type\"");
    } catch (const std::exception& e) {
      send(h, json{{"type", "error"}, {"message", std::string("bad message: ") + e.what()}}.dump());
      return;
    }
    const std::string type = message["type"];
    try {
      if (type == "subscribe") {
        auto sub = model_.subscribe(message.value("id", std::string()), message.value("source", std::string()),
                                    message.value("pattern", std::string()));
        auto old = client.subscriptions.find(sub.id);
        if (old != client.subscriptions.end()) model_.add_interest(old->second.source, -1);
        model_.add_interest(sub.source, +1);
        const std::string id = sub.id;
        client.subscriptions[id] = std::move(sub);
        reply(h, message, true, "subscribed to " + client.subscriptions[id].source + " (" +
                                    std::to_string(client.subscriptions[id].channels.size()) + " channels)");
        if (auto v = model_.values_since(client.subscriptions[id])) send(h, *v);
      } else if (type == "unsubscribe") {
        auto old = client.subscriptions.find(message.value("id", std::string()));
        if (old != client.subscriptions.end()) {
          model_.add_interest(old->second.source, -1);
          client.subscriptions.erase(old);
        }
      } else if (type == "set_param") {
        set_param(h, message);
      } else if (type == "play" || type == "pause" || type == "speed" || type == "seek") {
        backend_.replay_command(message, Backend::Clock::now());
        if (type == "seek") {  // the frame and values of step k at once, then the reply
          send_frame(h, client);
          for (auto& [id, sub] : client.subscriptions)
            if (auto v = model_.values_since(sub)) send(h, *v);
        }
        if (message.contains("seq")) reply(h, message, true, type);
      } else {
        throw std::invalid_argument("unknown message type '" + type + "'");
      }
    } catch (const std::exception& e) {
      if (message.contains("seq")) reply(h, message, false, e.what());
      else send(h, json{{"type", "error"}, {"message", e.what()}}.dump());
    }
  }

  void set_param(Handle h, const json& message) {
    if (!options_.control) {
      reply(h, message, false, "read-only viewer: start it with --control");
      return;
    }
    if (!message.contains("value") || !message["value"].is_number())
      throw std::invalid_argument("set_param needs a number \"value\"");
    const std::string owner = message.value("owner", std::string()), name = message.value("name", std::string());
    if (owner.empty() || name.empty()) throw std::invalid_argument("set_param needs \"owner\" and \"name\"");
    backend_.set_param(owner, name, message["value"].get<double>(), [this, h, message](bool ok, std::string text) {
      asio::post(io_, [this, h, message, ok, text] {
        if (clients_.count(h)) reply(h, message, ok, text);
      });
    });
  }

  // Sends `client` what is new. Returns false when its socket is too busy.
  void serve(Handle h, Client& client, Backend::Clock::time_point now) {
    for (const auto& text : model_.announcements_since(client.cursor.announcements)) send(h, text);
    const bool status_due = now - client.last_status >= std::chrono::seconds(1);
    if (auto s = model_.status_since(client.cursor.status, status_due)) {
      send(h, *s);
      client.last_status = now;
    }
    for (const auto& text : model_.events_since(client.cursor.events)) send(h, text);
    send_frame(h, client);
    for (auto& [id, sub] : client.subscriptions)
      if (auto v = model_.values_since(sub)) send(h, *v);
  }

  void round() {
    const auto now = Backend::Clock::now();
    backend_.tick(now);
    std::vector<Handle> stuck;
    for (auto& [h, client] : clients_) {
      websocketpp::lib::error_code ec;
      auto con = server_.get_con_from_hdl(h, ec);
      if (ec) continue;
      if (con->get_buffered_amount() > options_.skip_bytes) {
        // Still sending what it got before: skip it this round (it gets the newest state later).
        if (client.busy_since == Backend::Clock::time_point{}) client.busy_since = now;
        if (now - client.busy_since > options_.stuck_limit) stuck.push_back(h);
        continue;
      }
      client.busy_since = {};
      serve(h, client, now);
    }
    for (auto& h : stuck) {
      spdlog::warn("dropping a browser that took no data for {} s", options_.stuck_limit.count());
      websocketpp::lib::error_code ec;
      auto con = server_.get_con_from_hdl(h, ec);
      if (!ec) con->terminate(ec);
      close(h);
    }
    schedule();
  }

  // Rounds keep their cadence (25 a second) whatever a round took; one that fell behind starts afresh.
  void schedule() {
    const auto now = asio::steady_timer::clock_type::now();
    next_round_ += options_.round;
    if (next_round_ < now) next_round_ = now + options_.round;
    timer_.expires_at(next_round_);
    timer_.async_wait([this](const asio::error_code& ec) {
      if (!ec) round();
    });
  }

  ServerOptions options_;
  SceneModel& model_;
  Backend& backend_;
  asio::io_context io_;
  Server server_;
  asio::steady_timer timer_;
  asio::steady_timer::clock_type::time_point next_round_{};
  std::map<Handle, Client, std::owner_less<Handle>> clients_;
  std::shared_ptr<const std::string> framed_;  // the frame frame_message_ holds
  Server::message_ptr frame_message_;
};

WebServer::WebServer(ServerOptions options, SceneModel& model, Backend& backend)
    : impl_(std::make_unique<Impl>(std::move(options), model, backend)) {}
WebServer::~WebServer() = default;
void WebServer::listen() { impl_->listen(); }
uint16_t WebServer::port() const { return impl_->port(); }
void WebServer::run() { impl_->run(); }
void WebServer::stop() { impl_->stop(); }

}  // namespace lpz::viewer
