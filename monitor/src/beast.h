// The monitor's Boost.Beast adapter: the headers and the short names its server and its
// client use. Private to the monitor (server.cpp and client.cpp only).
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace bisector::monitor {
namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace ws = beast::websocket;
using tcp = net::ip::tcp;
}  // namespace bisector::monitor
