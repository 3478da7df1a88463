#pragma once

// Loopback audit of live processes, from /proc only: which inet sockets a process owns and what
// they are bound/connected to, and which IPv4 multicast groups the host's interfaces joined.
// Header-only so other integration tests (ros_interop audits the Cyclone DDS reader) reuse it.

#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace glocal::loopback_audit {

struct InetSocket {
  std::string table;        // "udp", "tcp", "udp6", "tcp6", "raw", "raw6"
  std::string local_hex;    // address:port as the kernel prints it
  std::string remote_hex;
  uint64_t inode = 0;
  std::string local;        // dotted address:port (IPv4 only; IPv6 stays hex)
  std::string remote;
  bool local_is_loopback = false;   // bound to 127.0.0.1 exactly
  bool remote_is_loopback_or_unset = false;
};

struct ProcessSockets {
  pid_t pid = 0;
  bool readable = false;                 // false: the process is gone or /proc not readable
  std::vector<uint64_t> socket_inodes;   // every socket:[inode] among its fds
  std::vector<InetSocket> inet;          // the ones that are UDP/TCP/raw sockets
};

namespace audit_detail {

inline std::string Ipv4FromHex(const std::string& hex_addr_port) {
  // Kernel format: 0100007F:1CE8 (address in host byte order on little-endian, port big).
  const size_t colon = hex_addr_port.find(':');
  if (colon == std::string::npos) return hex_addr_port;
  const std::string addr = hex_addr_port.substr(0, colon);
  const std::string port = hex_addr_port.substr(colon + 1);
  if (addr.size() != 8) return hex_addr_port;  // IPv6: leave as is
  const uint32_t a = static_cast<uint32_t>(std::stoul(addr, nullptr, 16));
  const unsigned p = static_cast<unsigned>(std::stoul(port, nullptr, 16));
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%u.%u.%u.%u:%u", a & 0xffu, (a >> 8) & 0xffu, (a >> 16) & 0xffu,
                (a >> 24) & 0xffu, p);
  return buf;
}

// inode -> socket, for one /proc/net table.
inline void ReadTable(const std::string& table, std::map<uint64_t, InetSocket>& out) {
  std::ifstream in("/proc/net/" + table);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string sl, local, remote, state, queues, timer, retr, uid, timeout;
    uint64_t inode = 0;
    if (!(fields >> sl >> local >> remote >> state >> queues >> timer >> retr >> uid >> timeout >>
          inode)) {
      continue;
    }
    InetSocket s;
    s.table = table;
    s.local_hex = local;
    s.remote_hex = remote;
    s.inode = inode;
    s.local = Ipv4FromHex(local);
    s.remote = Ipv4FromHex(remote);
    s.local_is_loopback = local.rfind("0100007F:", 0) == 0;
    s.remote_is_loopback_or_unset =
        remote.rfind("0100007F:", 0) == 0 || remote.rfind("00000000:", 0) == 0;
    out[inode] = s;
  }
}

}  // namespace audit_detail

inline ProcessSockets AuditProcess(pid_t pid) {
  ProcessSockets result;
  result.pid = pid;
  std::error_code ec;
  const std::filesystem::path fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  std::filesystem::directory_iterator it(fd_dir, ec);
  if (ec) return result;
  result.readable = true;
  for (; it != std::filesystem::directory_iterator(); it.increment(ec)) {
    if (ec) break;
    std::error_code link_ec;
    const std::string target = std::filesystem::read_symlink(it->path(), link_ec).string();
    if (link_ec) continue;  // fd closed meanwhile
    if (target.rfind("socket:[", 0) == 0) {
      result.socket_inodes.push_back(std::stoull(target.substr(8)));
    }
  }
  // Tables are read after the fds: a socket opened in between is simply not matched.
  std::map<uint64_t, InetSocket> tables;
  for (const char* table : {"udp", "tcp", "udp6", "tcp6", "raw", "raw6"}) {
    audit_detail::ReadTable(table, tables);
  }
  for (uint64_t inode : result.socket_inodes) {
    if (auto found = tables.find(inode); found != tables.end()) result.inet.push_back(found->second);
  }
  return result;
}

// Human-readable problems: any IPv6 or raw socket, any UDP/TCP socket not bound to 127.0.0.1,
// any connected socket whose peer is not 127.0.0.1. With `tolerate_wildcard_udp`, unconnected
// UDP sockets bound to 0.0.0.0 are listed in `tolerated` instead (Cyclone DDS 0.10 binds its
// receive sockets to INADDR_ANY whatever its interface configuration; it only sends on lo).
inline std::vector<std::string> LoopbackViolations(const ProcessSockets& sockets,
                                                   bool tolerate_wildcard_udp = false,
                                                   std::vector<std::string>* tolerated = nullptr) {
  std::vector<std::string> problems;
  for (const InetSocket& s : sockets.inet) {
    const std::string where = "pid " + std::to_string(sockets.pid) + " " + s.table + " inode " +
                              std::to_string(s.inode) + " local " + s.local + " remote " + s.remote;
    if (s.table != "udp" && s.table != "tcp") {
      problems.push_back(where + ": only IPv4 UDP/TCP sockets are allowed");
    } else if (!s.local_is_loopback) {
      const bool wildcard_udp = s.table == "udp" && s.local_hex.rfind("00000000:", 0) == 0 &&
                                s.remote_hex.rfind("00000000:", 0) == 0;
      if (tolerate_wildcard_udp && wildcard_udp) {
        if (tolerated != nullptr) tolerated->push_back(where + ": bound to 0.0.0.0 (receive only)");
      } else {
        problems.push_back(where + ": not bound to 127.0.0.1");
      }
    } else if (!s.remote_is_loopback_or_unset) {
      problems.push_back(where + ": peer is not 127.0.0.1");
    }
  }
  return problems;
}

struct IgmpMembership {
  std::string device;
  std::string group_hex;  // as in /proc/net/igmp, e.g. 010000E0 for 224.0.0.1
  std::string group;      // dotted
};

// Every (interface, IPv4 multicast group) the kernel lists in /proc/net/igmp.
inline std::vector<IgmpMembership> ReadIgmp(const std::string& path = "/proc/net/igmp") {
  std::vector<IgmpMembership> out;
  std::ifstream in(path);
  std::string line;
  std::string device;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream fields(line);
    if (line[0] != ' ' && line[0] != '\t') {
      // "1\tlo        :     1      V3"
      std::string idx;
      fields >> idx >> device;
      if (!device.empty() && device.back() == ':') device.pop_back();
      continue;
    }
    std::string group;
    fields >> group;
    if (group.size() != 8) continue;
    IgmpMembership m;
    m.device = device;
    m.group_hex = group;
    // Group is printed as the raw 32-bit value in host (little-endian) order.
    m.group = audit_detail::Ipv4FromHex(group + ":0");
    m.group = m.group.substr(0, m.group.size() - 2);
    out.push_back(m);
  }
  return out;
}

inline constexpr const char* kAllHostsGroupHex = "010000E0";     // 224.0.0.1
inline constexpr const char* kRtpsDefaultGroupHex = "0100FFEF";  // 239.255.0.1

}  // namespace glocal::loopback_audit
