// The firmware's portable core on the host: the same src/ files the Mega runs, with simulated steppers.
//
//   wrist_fw_host --selftest FILE      check the shared protocol vectors (test/vectors/protocol_vectors.txt)
//   wrist_fw_host --pty [--link PATH] [--boot-id N]
//                                      serve the protocol on a new pseudo-terminal; prints "PTY <slave path>"
//                                      on stdout (and points the symlink PATH at it), runs until SIGINT/SIGTERM;
//                                      N is the boot id in HELLO_REPLY (default 1: a board's first boot)
//   wrist_fw_host --stdio [--boot-id N]  serve the protocol on stdin/stdout
//   wrist_fw_host --script             answer script lines on stdin, one output line each, for differential
//                                      tests against the Python implementation:
//                                        parse <hex>   -> "<rejected> <wire of each frame>..." (fresh parser)
//                                        reset [<id>]  -> "ok" (a freshly booted device at t = 0, boot id <id>,
//                                                         default 1)
//                                        next_boot_id <n> -> the boot id after EEPROM counter value n
//                                        send <hex>    -> the concatenated reply frames ("-" for none)
//                                        advance <ms>  -> "ok" (per ms: plan, ticks, watchdog check)
//                                        positions     -> the step count of each motor
//                                        targets       -> the (moving) target of each motor, steps
//
// In serving mode every elapsed millisecond runs one speed plan and TICKS_PER_PLAN timer ticks, exactly as
// the Mega's loop and Timer1 interrupt do, then the protocol watchdog, all on the steady clock.
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cobs.h"
#include "config.h"
#include "crc16.h"
#include "device.h"
#include "frame.h"

using wrist::Device;
using wrist::Frame;
using wrist::FrameParser;

namespace {

volatile sig_atomic_t stop_requested = 0;

void on_signal(int) { stop_requested = 1; }

typedef std::vector<uint8_t> Bytes;

Bytes unhex(const std::string& text) {
  Bytes out;
  if (text == "-") return out;
  for (size_t i = 0; i + 1 < text.size(); i += 2) {
    out.push_back(static_cast<uint8_t>(strtoul(text.substr(i, 2).c_str(), nullptr, 16)));
  }
  return out;
}

std::string tohex(const Bytes& data) {
  if (data.empty()) return "-";
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < data.size(); ++i) {
    out += digits[data[i] >> 4];
    out += digits[data[i] & 0x0F];
  }
  return out;
}

Bytes wire_of(const Frame& frame) {
  uint8_t buffer[wrist::MAX_ENCODED];
  size_t length = wrist::encode_frame(frame, buffer);
  return Bytes(buffer, buffer + length);
}

// The device as the Mega's loop drives it: bytes in, replies out, rejected frames counted.
struct Link {
  explicit Link(uint32_t boot_id = wrist::FIRST_BOOT_ID) : device(0, boot_id) {}

  Device device;
  FrameParser parser;
  uint32_t now_ms = 0;

  Bytes feed(const Bytes& data) {
    Bytes replies;
    for (size_t i = 0; i < data.size(); ++i) {
      uint16_t before = parser.rejected();
      Frame request;
      if (parser.feed(data[i], request)) {
        Frame reply;
        device.handle(request, now_ms, reply);
        Bytes wire = wire_of(reply);
        replies.insert(replies.end(), wire.begin(), wire.end());
      }
      device.note_rejected_frames(static_cast<uint16_t>(parser.rejected() - before));
    }
    return replies;
  }

  void advance_one_ms() {
    ++now_ms;
    device.plan();
    for (uint16_t i = 0; i < wrist::TICKS_PER_PLAN; ++i) device.tick();
    device.check_watchdog(now_ms);
  }
};

int selftest(const char* path) {
  std::ifstream file(path);
  if (!file) {
    fprintf(stderr, "wrist_fw_host: cannot read vectors file %s\n", path);
    return 2;
  }
  std::string line;
  int number = 0, checked = 0, failed = 0;
  Link* session = nullptr;
  std::string name;
  while (std::getline(file, line)) {
    ++number;
    size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    std::istringstream in(line);
    std::vector<std::string> t;
    std::string token;
    while (in >> token) t.push_back(token);
    if (t.empty()) continue;
    std::string problem;
    const std::string& kind = t[0];
    if (kind == "session") {  // session <name> [<boot id>]
      delete session;
      session = new Link(t.size() > 2 ? static_cast<uint32_t>(strtoul(t[2].c_str(), nullptr, 10))
                                      : wrist::FIRST_BOOT_ID);
      name = t[1];
      continue;
    }
    if (kind == "end") {
      delete session;
      session = nullptr;
      continue;
    }
    ++checked;
    if (kind == "crc") {
      Bytes data = unhex(t[1]);
      char got[8];
      snprintf(got, sizeof got, "%04x", wrist::crc16(data.data(), data.size()));
      if (t[2] != got) problem = std::string("crc16 gives ") + got;
    } else if (kind == "cobs") {
      Bytes data = unhex(t[1]);
      Bytes out(data.size() + data.size() / 254 + 2);
      out.resize(wrist::cobs_encode(data.data(), data.size(), out.data()));
      if (tohex(out) != t[2]) problem = "cobs_encode gives " + tohex(out);
      Bytes back(out.size());
      int length = wrist::cobs_decode(out.data(), out.size(), back.data());
      if (length < 0 || Bytes(back.begin(), back.begin() + length) != data) problem += " cobs_decode differs";
    } else if (kind == "frame") {
      Frame frame;
      frame.type = static_cast<uint8_t>(strtoul(t[1].c_str(), nullptr, 16));
      frame.seq = static_cast<uint8_t>(strtoul(t[2].c_str(), nullptr, 16));
      Bytes body = unhex(t[3]);
      frame.length = static_cast<uint8_t>(body.size());
      memcpy(frame.body, body.data(), body.size());
      if (tohex(wire_of(frame)) != t[4]) problem = "encode_frame gives " + tohex(wire_of(frame));
    } else if (kind == "parse") {
      FrameParser parser;
      Bytes stream = unhex(t[1]);
      std::vector<std::string> got;
      for (size_t i = 0; i < stream.size(); ++i) {
        Frame frame;
        if (parser.feed(stream[i], frame)) got.push_back(tohex(wire_of(frame)));
      }
      got.insert(got.begin(), std::to_string(parser.rejected()));
      std::vector<std::string> want(t.begin() + 2, t.end());
      if (got != want) problem = "parser yields different frames or rejections";
    } else if (kind == "send" || kind == "advance" || kind == "positions" || kind == "targets") {
      if (session == nullptr) {
        fprintf(stderr, "line %d: %s outside a session\n", number, kind.c_str());
        return 2;
      }
      if (kind == "send") {
        std::string got = tohex(session->feed(unhex(t[1])));
        if (got != t[2]) problem = "session " + name + ": reply " + got;
      } else if (kind == "advance") {
        long count = strtol(t[1].c_str(), nullptr, 10);
        for (long i = 0; i < count; ++i) session->advance_one_ms();
      } else {
        bool positions = kind == "positions";
        std::string got, want;
        for (uint8_t i = 0; i < wrist::MOTOR_COUNT && 1u + i < t.size(); ++i) {
          const wrist::Stepper& channel = session->device.channel(i);
          got += std::to_string(positions ? channel.position() : channel.target()) + " ";
          want += t[1 + i] + " ";
        }
        if (t.size() != 1u + wrist::MOTOR_COUNT) {
          problem = "session " + name + ": " + kind + " needs one value per motor";
        } else if (got != want) {
          problem = "session " + name + ": " + kind + " " + got + "expected " + want;
        }
      }
    } else {
      fprintf(stderr, "line %d: unknown vector kind %s\n", number, kind.c_str());
      return 2;
    }
    if (!problem.empty()) {
      ++failed;
      fprintf(stderr, "line %d: %s\n", number, problem.c_str());
    }
  }
  delete session;
  printf("wrist_fw_host selftest: %d vectors, %d failed (%s)\n", checked, failed, path);
  return failed == 0 ? 0 : 1;
}

int script() {
  Link* link = new Link();
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    std::string kind, argument;
    in >> kind >> argument;
    if (kind == "parse") {
      FrameParser parser;
      Bytes stream = unhex(argument);
      std::string out;
      for (size_t i = 0; i < stream.size(); ++i) {
        Frame frame;
        if (parser.feed(stream[i], frame)) out += " " + tohex(wire_of(frame));
      }
      std::cout << parser.rejected() << out << "\n";
    } else if (kind == "reset") {
      delete link;
      link = new Link(argument.empty() ? wrist::FIRST_BOOT_ID
                                       : static_cast<uint32_t>(strtoul(argument.c_str(), nullptr, 10)));
      std::cout << "ok\n";
    } else if (kind == "next_boot_id") {
      std::cout << wrist::next_boot_id(static_cast<uint32_t>(strtoul(argument.c_str(), nullptr, 10))) << "\n";
    } else if (kind == "send") {
      std::cout << tohex(link->feed(unhex(argument))) << "\n";
    } else if (kind == "advance") {
      long count = strtol(argument.c_str(), nullptr, 10);
      for (long i = 0; i < count; ++i) link->advance_one_ms();
      std::cout << "ok\n";
    } else if (kind == "positions" || kind == "targets") {
      for (uint8_t i = 0; i < wrist::MOTOR_COUNT; ++i) {
        const wrist::Stepper& channel = link->device.channel(i);
        std::cout << (i ? " " : "") << (kind == "positions" ? channel.position() : channel.target());
      }
      std::cout << "\n";
    } else {
      std::cout << "error unknown script line: " << line << "\n";
    }
    std::cout.flush();
  }
  delete link;
  return 0;
}

uint64_t steady_ms() {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<uint64_t>(now.tv_sec) * 1000u + static_cast<uint64_t>(now.tv_nsec) / 1000000u;
}

int serve(int in_fd, int out_fd, uint32_t boot_id) {
  Link link(boot_id);
  uint64_t start = steady_ms();
  uint8_t buffer[256];
  while (!stop_requested) {
    struct pollfd poll_fd = {in_fd, POLLIN, 0};
    int ready = poll(&poll_fd, 1, 1);
    if (ready > 0 && (poll_fd.revents & POLLIN)) {
      ssize_t count = read(in_fd, buffer, sizeof buffer);
      if (count > 0) {
        Bytes replies = link.feed(Bytes(buffer, buffer + count));
        if (!replies.empty() && write(out_fd, replies.data(), replies.size()) < 0 && errno != EAGAIN) {
          perror("wrist_fw_host: write");
        }
      } else if (count == 0 && in_fd == STDIN_FILENO) {
        break;  // end of input in --stdio mode
      }
    }
    uint64_t elapsed = steady_ms() - start;
    // After a stall (the process was stopped) do not replay seconds of motion: the watchdog still sees it.
    if (elapsed > link.now_ms + 100) {
      uint32_t skip = static_cast<uint32_t>(elapsed - link.now_ms - 100);
      link.now_ms += skip;
    }
    while (link.now_ms < elapsed) link.advance_one_ms();
  }
  return 0;
}

int serve_pty(const char* link_path, uint32_t boot_id) {
  int master = -1, slave = -1;
  char name[256];
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    perror("wrist_fw_host: openpty");
    return 2;
  }
  struct termios raw;
  tcgetattr(slave, &raw);
  cfmakeraw(&raw);  // a plain byte pipe, like the Mega's USB CDC port
  tcsetattr(slave, TCSANOW, &raw);
  if (link_path != nullptr) {
    unlink(link_path);
    if (symlink(name, link_path) != 0) {
      perror("wrist_fw_host: symlink");
      return 2;
    }
  }
  printf("PTY %s\n", name);
  fflush(stdout);
  // Our own slave descriptor stays open so the host may close and reopen the port (as the driver does).
  int result = serve(master, master, boot_id);
  if (link_path != nullptr) unlink(link_path);
  close(slave);
  close(master);
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  if (argc == 3 && strcmp(argv[1], "--selftest") == 0) return selftest(argv[2]);
  if (argc == 2 && strcmp(argv[1], "--script") == 0) return script();
  if (argc >= 2 && (strcmp(argv[1], "--pty") == 0 || strcmp(argv[1], "--stdio") == 0)) {
    const bool pty = strcmp(argv[1], "--pty") == 0;
    const char* link_path = nullptr;
    uint32_t boot_id = wrist::FIRST_BOOT_ID;
    bool valid = true;
    for (int i = 2; i < argc; i += 2) {
      if (i + 1 >= argc) {
        valid = false;
      } else if (pty && strcmp(argv[i], "--link") == 0) {
        link_path = argv[i + 1];
      } else if (strcmp(argv[i], "--boot-id") == 0) {
        char* end = nullptr;
        unsigned long value = strtoul(argv[i + 1], &end, 0);
        valid = valid && *end == '\0' && value >= 1 && value <= 0xFFFFFFFEUL;
        boot_id = static_cast<uint32_t>(value);
      } else {
        valid = false;
      }
    }
    if (!valid) {
      fprintf(stderr, "usage: wrist_fw_host --pty [--link PATH] [--boot-id 1..4294967294] | --stdio [--boot-id N]\n");
      return 2;
    }
    return pty ? serve_pty(link_path, boot_id) : serve(STDIN_FILENO, STDOUT_FILENO, boot_id);
  }
  fprintf(stderr,
          "usage: wrist_fw_host --selftest VECTORS | --pty [--link PATH] [--boot-id N] | --stdio [--boot-id N] |"
          " --script\n"
          "  (the wrist firmware's portable core with simulated steppers; see firmware/README.md)\n");
  return 2;
}
