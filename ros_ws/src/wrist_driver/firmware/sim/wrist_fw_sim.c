/* Runs the real Mega 2560 firmware (build-mega-atmega2560/wrist_fw.elf) in simavr, instruction by instruction.
 *
 *   wrist_fw_sim FIRMWARE.elf ISR_ADDRESS SCRIPT LINGER_MS
 *   wrist_fw_sim FIRMWARE.elf --pty LINK_PATH
 *
 * The second form serves USART0 on a new pseudo-terminal (LINK_PATH becomes a symlink to it; "PTY <path>" is
 * printed), paced to the wall clock (never ahead of it), until SIGINT or SIGTERM: the real driver can then
 * talk to the real firmware binary.
 *
 * SCRIPT lines are "<time_ms> <hex bytes>": from that simulated time the bytes go into USART0 at the pace of
 * 115200 Bd (one byte per 86.8 us). Every byte the firmware transmits is collected; each complete frame
 * (bytes up to a 0x00) is printed as "rx <time_us> <hex>". ISR_ADDRESS is the byte address of the step
 * interrupt (__vector_17, TIMER1_COMPA, from avr-nm); every invocation is timed in cycles from its first
 * instruction to its reti. PORTA's pins are watched (STEP of motor 1..4 on PA0 PA2 PA4 PA6, its DIR on PA1
 * PA3 PA5 PA7, high = negative): each STEP rising edge counts one step, signed by its DIR level at that edge,
 * and the DM542's pulse timings are measured in cycles (16 MHz): the shortest STEP high time, the shortest
 * STEP low time between two pulses of a motor and the shortest time from a DIR change to the next STEP rising
 * edge of that motor (only edges after a DIR change; a DIR change in the same write as the edge counts 0).
 * The run ends LINGER_MS after the last scripted byte and prints
 * "isr <count> <max cycles> <mean cycles> <busy fraction>",
 * "pins <steps m1> <steps m2> <steps m3> <steps m4> <min high> <min low> <min dir set-up>" (a minimum never
 * observed is -1) and "end <simulated ms>".
 */
#include <errno.h>
#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <avr_ioport.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>

#define FREQUENCY 16000000UL
#define BYTE_CYCLES (FREQUENCY * 10 / 115200)

typedef struct {
  uint64_t at_cycle;
  uint8_t byte;
} scripted_byte_t;

static uint8_t rx_frame[512];
static size_t rx_length = 0;
static avr_t* avr = NULL;
static int pty_master = -1;
static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int signal_number) {
  (void)signal_number;
  stop_requested = 1;
}

static void on_uart_output(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)param;
  uint8_t byte = (uint8_t)value;
  if (pty_master >= 0) {
    if (write(pty_master, &byte, 1) < 0 && errno != EAGAIN && errno != EIO) perror("wrist_fw_sim: write");
    return;
  }
  if (rx_length < sizeof rx_frame) rx_frame[rx_length++] = byte;
  if (byte == 0) {
    printf("rx %llu ", (unsigned long long)(avr->cycle * 1000000ULL / FREQUENCY));
    for (size_t i = 0; i < rx_length; ++i) printf("%02x", rx_frame[i]);
    printf("\n");
    rx_length = 0;
  }
}

// PORTA as the pins show it: the notifications of one write only update these; the main loop then takes
// the write's changes as one event (DIR changes before STEP edges), after every instruction.
static uint8_t porta_levels = 0;
static uint64_t porta_write_cycle = 0;

static void on_porta_pin(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  uint8_t bit = (uint8_t)(1u << (uintptr_t)param);
  uint8_t levels = value ? (uint8_t)(porta_levels | bit) : (uint8_t)(porta_levels & ~bit);
  if (levels != porta_levels) {
    porta_levels = levels;
    porta_write_cycle = avr->cycle;
  }
}

#define MOTORS 4
#define NEVER UINT64_MAX

typedef struct {
  uint8_t seen;  // the levels already accounted for
  int64_t steps[MOTORS];
  uint64_t rise[MOTORS], fall[MOTORS], dir_change[MOTORS];  // NEVER: none yet (dir_change: none pending)
  uint64_t min_high, min_low, min_setup;
} pin_stats_t;

static void pin_stats_init(pin_stats_t* stats) {
  memset(stats, 0, sizeof *stats);
  for (int m = 0; m < MOTORS; ++m) stats->rise[m] = stats->fall[m] = stats->dir_change[m] = NEVER;
  stats->min_high = stats->min_low = stats->min_setup = NEVER;
}

static void keep_min(uint64_t* minimum, uint64_t value) {
  if (value < *minimum) *minimum = value;
}

static void pin_stats_update(pin_stats_t* stats, uint8_t levels, uint64_t at) {
  uint8_t changed = levels ^ stats->seen;
  for (int m = 0; m < MOTORS; ++m) {
    uint8_t step_bit = (uint8_t)(1u << (2 * m)), dir_bit = (uint8_t)(1u << (2 * m + 1));
    if (changed & dir_bit) stats->dir_change[m] = at;
    if (!(changed & step_bit)) continue;
    if (levels & step_bit) {
      stats->steps[m] += (levels & dir_bit) ? -1 : 1;
      if (stats->fall[m] != NEVER) keep_min(&stats->min_low, at - stats->fall[m]);
      if (stats->dir_change[m] != NEVER) keep_min(&stats->min_setup, at - stats->dir_change[m]);
      stats->dir_change[m] = NEVER;
      stats->rise[m] = at;
    } else {
      if (stats->rise[m] != NEVER) keep_min(&stats->min_high, at - stats->rise[m]);
      stats->fall[m] = at;
    }
  }
  stats->seen = levels;
}

static long long or_minus_one(uint64_t minimum) { return minimum == NEVER ? -1 : (long long)minimum; }

static int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

static avr_t* load(const char* path) {
  elf_firmware_t firmware;
  memset(&firmware, 0, sizeof firmware);
  if (elf_read_firmware(path, &firmware) != 0) {
    fprintf(stderr, "wrist_fw_sim: cannot read %s\n", path);
    exit(2);
  }
  strcpy(firmware.mmcu, "atmega2560");
  firmware.frequency = FREQUENCY;
  avr_t* mcu = avr_make_mcu_by_name(firmware.mmcu);
  if (mcu == NULL) {
    fprintf(stderr, "wrist_fw_sim: simavr has no atmega2560 core\n");
    exit(2);
  }
  avr_init(mcu);
  avr_load_firmware(mcu, &firmware);
  mcu->frequency = FREQUENCY;
  uint32_t flags = 0;
  avr_ioctl(mcu, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~AVR_UART_FLAG_STDIO;  // the firmware's bytes are binary frames, not console text
  avr_ioctl(mcu, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_register_notify(avr_io_getirq(mcu, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_output, NULL);
  return mcu;
}

static uint64_t wall_us(void) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return (uint64_t)now.tv_sec * 1000000u + (uint64_t)now.tv_nsec / 1000u;
}

static int serve_pty(const char* elf, const char* link_path) {
  int slave = -1;
  char name[256];
  if (openpty(&pty_master, &slave, name, NULL, NULL) != 0) {
    perror("wrist_fw_sim: openpty");
    return 2;
  }
  struct termios raw;
  tcgetattr(slave, &raw);
  cfmakeraw(&raw);
  tcsetattr(slave, TCSANOW, &raw);
  fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
  unlink(link_path);
  if (symlink(name, link_path) != 0) {
    perror("wrist_fw_sim: symlink");
    return 2;
  }
  printf("PTY %s\n", name);
  fflush(stdout);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  avr = load(elf);
  avr_irq_t* uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  uint8_t pending[4096];
  size_t pending_start = 0, pending_end = 0;
  uint64_t started = wall_us();
  while (!stop_requested) {
    // One byte time of simulation, then at most one byte into the UART: the pace of 115200 Bd.
    uint64_t until = avr->cycle + BYTE_CYCLES;
    while (avr->cycle < until) {
      int state = avr_run(avr);
      if (state == cpu_Done || state == cpu_Crashed) {
        fprintf(stderr, "wrist_fw_sim: firmware stopped (state %d)\n", state);
        return 1;
      }
    }
    if (pending_start == pending_end) {
      pending_start = pending_end = 0;
      ssize_t count = read(pty_master, pending, sizeof pending);
      if (count > 0) pending_end = (size_t)count;
    }
    if (pending_start < pending_end) avr_raise_irq(uart_in, pending[pending_start++]);
    uint64_t simulated_us = avr->cycle * 1000000ULL / FREQUENCY;
    uint64_t elapsed_us = wall_us() - started;
    if (simulated_us > elapsed_us + 1000) usleep((useconds_t)(simulated_us - elapsed_us));
  }
  unlink(link_path);
  close(slave);
  close(pty_master);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 4 && strcmp(argv[2], "--pty") == 0) return serve_pty(argv[1], argv[3]);
  if (argc != 5) {
    fprintf(stderr, "usage: wrist_fw_sim FIRMWARE.elf ISR_ADDRESS SCRIPT LINGER_MS | FIRMWARE.elf --pty LINK\n");
    return 2;
  }
  uint32_t isr_address = (uint32_t)strtoul(argv[2], NULL, 16);
  uint64_t linger_cycles = strtoull(argv[4], NULL, 10) * (FREQUENCY / 1000);

  size_t capacity = 1 << 16, count = 0;
  scripted_byte_t* script = malloc(capacity * sizeof *script);
  FILE* file = fopen(argv[3], "r");
  if (file == NULL) {
    perror("wrist_fw_sim: script");
    return 2;
  }
  char line[8192];
  uint64_t next_free = 0;
  while (fgets(line, sizeof line, file)) {
    char* cursor = line;
    double at_ms = strtod(cursor, &cursor);
    while (*cursor == ' ') ++cursor;
    uint64_t at = (uint64_t)(at_ms * (FREQUENCY / 1000));
    if (at < next_free) at = next_free;
    for (; hex_value(cursor[0]) >= 0 && hex_value(cursor[1]) >= 0; cursor += 2) {
      if (count == capacity) script = realloc(script, (capacity *= 2) * sizeof *script);
      script[count].at_cycle = at;
      script[count].byte = (uint8_t)(hex_value(cursor[0]) * 16 + hex_value(cursor[1]));
      ++count;
      at += BYTE_CYCLES;
    }
    next_free = at;
  }
  fclose(file);

  avr = load(argv[1]);
  avr_irq_t* uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  for (uintptr_t pin = 0; pin < 8; ++pin) {
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('A'), (int)pin), on_porta_pin,
                            (void*)pin);
  }
  pin_stats_t pins;
  pin_stats_init(&pins);

  uint64_t end_cycle = (count ? script[count - 1].at_cycle : 0) + linger_cycles;
  size_t sent = 0;
  uint64_t isr_count = 0, isr_max = 0, isr_total = 0, isr_entry = 0;
  int in_isr = 0;
  while (avr->cycle < end_cycle) {
    while (sent < count && script[sent].at_cycle <= avr->cycle) avr_raise_irq(uart_in, script[sent++].byte);
    uint32_t pc = avr->pc;
    if (pc == isr_address && !in_isr) {
      in_isr = 1;
      isr_entry = avr->cycle;
    }
    int is_reti = in_isr && avr->flash[pc] == 0x18 && avr->flash[pc + 1] == 0x95;
    int state = avr_run(avr);
    if (porta_levels != pins.seen) pin_stats_update(&pins, porta_levels, porta_write_cycle);
    if (is_reti) {
      uint64_t spent = avr->cycle - isr_entry;
      in_isr = 0;
      ++isr_count;
      isr_total += spent;
      if (spent > isr_max) isr_max = spent;
    }
    if (state == cpu_Done || state == cpu_Crashed) {
      fprintf(stderr, "wrist_fw_sim: firmware stopped (state %d) at cycle %llu\n", state,
              (unsigned long long)avr->cycle);
      return 1;
    }
  }
  double busy = (double)isr_total / (double)avr->cycle;
  printf("isr %llu %llu %.1f %.4f\n", (unsigned long long)isr_count, (unsigned long long)isr_max,
         isr_count ? (double)isr_total / (double)isr_count : 0.0, busy);
  printf("pins %lld %lld %lld %lld %lld %lld %lld\n", (long long)pins.steps[0], (long long)pins.steps[1],
         (long long)pins.steps[2], (long long)pins.steps[3], or_minus_one(pins.min_high),
         or_minus_one(pins.min_low), or_minus_one(pins.min_setup));
  printf("end %llu\n", (unsigned long long)(avr->cycle * 1000ULL / FREQUENCY));
  return 0;
}
