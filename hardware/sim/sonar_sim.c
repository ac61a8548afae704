// sonar_sim: the sonar rig's unmodified firmware (.elf) on a simulated
// ATmega328P at 16 MHz (simavr), wired to virtual parts as on the Uno of
// hardware/README.md (the pins come from the firmware's own config.h):
//
//   - the UART on a pseudo-terminal (simavr's uart_pty part): the host opens
//     the port this prints, as it would a board's /dev/ttyACM0;
//   - an HC-SR04 on TRIG/ECHO whose echo times come from the kit: for each
//     ping the harness writes "ping T_US X Y HEADING PAN TILT" (us, m, m, rad,
//     rad, rad: the rig's true pose) on its standard output and reads back
//     "tof SECONDS" or "none" on its standard input (`kit rig simavr` answers
//     with the scenario's world);
//   - two 28BYJ-48 steppers decoded from their coil pins (stepper.h): the pan
//     and tilt of a ping are where the rotors really are;
//   - a differential-drive base decoded from the motor driver's PWM and DIR
//     pins (base.h), which follows the firmware's drive and turn commands;
//   - a home switch per axis on its pin (to GND, the firmware's INPUT_PULLUP):
//     a tab closes it while the rotor stands where it started, modulo a turn
//     (pan pointing right, tilt level), for a build with HAVE_HOME_SWITCHES 1,
//     with --switches only (a build without switches never reads them, and
//     following the rotors for them costs the simulation about five times its
//     time);
//   - the Uno's reset when the host opens the port (DTR): the firmware starts
//     afresh and says V, the base and the rotors stay where they are.
//
// The AVR runs as fast as the PC allows; all times are AVR time (cycles at
// 16 MHz).  Usage:
//
//   sonar_sim FIRMWARE.elf [--pose X Y HEADING] [--trace FILE] [--for SECONDS]
//
// The first line on standard output is "port /dev/pts/N".  --trace writes
// one line per event in AVR microseconds: coil patterns, wheel duties, pings
// and the firmware's serial lines, for tests and for looking.  The harness
// ends on SIGTERM/SIGINT, when its standard input closes, or when the
// firmware stops (or after --for SECONDS of AVR time).
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/inotify.h>
#include <sys/prctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/parts/uart_pty.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>
#include <simavr/sim_time.h>

#include "base.h"
#include "hcsr04.h"
#include "stepper.h"

// The firmware's pins and constants (Arduino Uno numbering).
#define A0 14
#define A1 15
#define A2 16
#define A3 17
#define A4 18
#define A5 19
#include "config.h"

_Static_assert(PIN_LEFT_PWM == 9 && PIN_RIGHT_PWM == 10,
               "the base decoder reads timer 1 (OC1A = pin 9, OC1B = pin 10)");

#define F_CPU_HZ 16000000UL
enum { AXIS_PAN = 0, AXIS_TILT = 1 };
// ATmega328P data addresses.
#define R_TCCR1A 0x80
#define R_OCR1AL 0x88
#define R_OCR1BL 0x8A
#define COM1A1 7
#define COM1B1 5

// Uno pin -> AVR port and bit: D0-D7 = PD0-7, D8-D13 = PB0-5, A0-A5 = PC0-5.
static char pin_port(uint8_t pin) { return pin < 8 ? 'D' : pin < 14 ? 'B' : 'C'; }
static uint8_t pin_bit(uint8_t pin) { return pin < 8 ? pin : pin < 14 ? pin - 8 : pin - 14; }

typedef struct rig_t {
  avr_t *avr;
  uint8_t port[3];  // PORTB, PORTC, PORTD as last written
  stepper_t axis[2];
  base_t base;
  hcsr04_t sonar;
  avr_irq_t *home_pin[2];  // the home switches' input pins
  int8_t home[2];          // each switch closed (1), open (0), not yet told (-1)
  FILE *kit_out;     // the kit's pipe (our original standard output)
  FILE *trace;
  char line[96];     // the firmware's serial line under way, for the trace
  uint8_t line_len;
  uint64_t line_us;
} rig_t;

static rig_t rig;
static volatile sig_atomic_t stop;
static int opened = -1;        // inotify: the host opened the port
static int hold = -1;          // our own fd on the port's side of the pty
static uint8_t reset_due;      // ... so the board resets, as an Uno's DTR does
static uint32_t resets;
static int attached;           // hosts that have the port open now

static uint64_t now_us(void) { return avr_cycles_to_usec(rig.avr, rig.avr->cycle); }

static uint8_t level(uint8_t pin) {
  return (rig.port[pin_port(pin) - 'B'] >> pin_bit(pin)) & 1;
}

static void trace(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void trace(const char *fmt, ...) {
  if (!rig.trace) return;
  va_list ap;
  va_start(ap, fmt);
  fprintf(rig.trace, "%llu ", (unsigned long long)now_us());
  vfprintf(rig.trace, fmt, ap);
  fputc('\n', rig.trace);
  va_end(ap);
}

static const uint8_t home_pins[2] = {PIN_PAN_HOME, PIN_TILT_HOME};
static int switches = 0;  // --switches: the home switches are fitted

// A home switch is closed while its rotor stands where it started, modulo a
// turn: closed pulls the pin low, open leaves it to the pull-up.  The levels
// are also the pins' external pulls, or simavr would raise an INPUT_PULLUP
// pin to 1 whenever the firmware writes its port.
static void switch_changed(int a) {
  stepper_t *m = &rig.axis[a];
  stepper_settle(m, now_us());
  int8_t closed = m->rotor % m->steps_per_rev == 0;
  int8_t was = rig.home[a];
  if (closed == was) return;
  rig.home[a] = closed;
  char name = pin_port(home_pins[a]);
  avr_ioport_external_t ext = {.name = (unsigned long)name, .mask = 0, .value = 0};
  for (int k = 0; k < 2; ++k) {
    if (pin_port(home_pins[k]) != name) continue;
    ext.mask |= 1u << pin_bit(home_pins[k]);
    if (rig.home[k] != 1) ext.value |= 1u << pin_bit(home_pins[k]);
  }
  avr_ioctl(rig.avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(name), &ext);
  // simavr passes on only a change of the pin's IRQ, and a reset clears PIN
  // without it: after one, raise the other level first.
  if (was < 0) avr_raise_irq(rig.home_pin[a], closed);
  avr_raise_irq(rig.home_pin[a], !closed);
  trace("%s switch %d", m->name, closed);
}

// STEPPER_REACH_US after a coil change the rotor has got where it was pulled.
static avr_cycle_count_t rotor_arrived(avr_t *avr, avr_cycle_count_t when, void *p) {
  (void)avr;
  (void)when;
  switch_changed((int)(intptr_t)p);
  return 0;
}

static void coils_changed(void) {
  static const uint8_t *pins[2] = {PAN_PINS, TILT_PINS};
  for (int a = 0; a < 2; ++a) {
    uint8_t pattern = 0;
    for (int i = 0; i < 4; ++i) pattern |= level(pins[a][i]) << i;
    if (stepper_coils(&rig.axis[a], pattern, now_us())) {
      trace("%s coils %X", rig.axis[a].name, pattern);
      if (switches)
        avr_cycle_timer_register_usec(rig.avr, STEPPER_REACH_US + 1, rotor_arrived,
                                      (void *)(intptr_t)a);
    }
  }
}

// The wheels' signed duties from timer 1 and the DIR pins (read a cycle after
// the write that changed them, so every register holds its new value).
static avr_cycle_count_t wheels_changed(avr_t *avr, avr_cycle_count_t when, void *p) {
  (void)when;
  (void)p;
  uint8_t tccr = avr->data[R_TCCR1A];
  uint16_t ocr[2] = {(uint16_t)(avr->data[R_OCR1AL] | avr->data[R_OCR1AL + 1] << 8),
                     (uint16_t)(avr->data[R_OCR1BL] | avr->data[R_OCR1BL + 1] << 8)};
  uint8_t com[2] = {(uint8_t)((tccr >> COM1A1) & 1), (uint8_t)((tccr >> COM1B1) & 1)};
  uint8_t pwm_pin[2] = {PIN_LEFT_PWM, PIN_RIGHT_PWM};
  uint8_t dir_pin[2] = {PIN_LEFT_DIR, PIN_RIGHT_DIR};
  double duty[2];
  for (int w = 0; w < 2; ++w) {
    // PWM connected: its duty; disconnected: the pin is plain high or low.
    double d = com[w] ? (ocr[w] > 255 ? 255 : ocr[w]) : level(pwm_pin[w]) * 255.0;
    duty[w] = level(dir_pin[w]) ? d : -d;
  }
  if (base_wheels(&rig.base, duty[0], duty[1], now_us()))
    trace("wheels %.0f %.0f pose %.6f %.6f %.6f", duty[0], duty[1], rig.base.x,
          rig.base.y, rig.base.heading);
  return 0;
}

static void port_written(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  char name = (char)(intptr_t)param;
  if (rig.port[name - 'B'] == (uint8_t)value) return;  // the LED, every loop
  rig.port[name - 'B'] = (uint8_t)value;
  coils_changed();
  hcsr04_trig(&rig.sonar, level(PIN_TRIG));
  avr_cycle_timer_register(rig.avr, 1, wheels_changed, NULL);
}

static void timer1_written(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param) {
  (void)addr;
  (void)v;
  (void)param;
  avr_cycle_timer_register(avr, 1, wheels_changed, NULL);
}

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  if (!rig.line_len) rig.line_us = now_us();
  if (value == '\r' || value == '\n') {
    if (rig.line_len && rig.trace) {
      rig.line[rig.line_len] = '\0';
      fprintf(rig.trace, "%llu tx %s\n", (unsigned long long)rig.line_us, rig.line);
    }
    rig.line_len = 0;
  } else if (rig.line_len < sizeof rig.line - 1) {
    rig.line[rig.line_len++] = (char)value;
  }
}

// The HC-SR04's question to the kit: the time of flight of this ping.
static double ask_kit(void *param, uint64_t t) {
  (void)param;
  base_advance(&rig.base, t);
  double pan = stepper_angle(&rig.axis[AXIS_PAN], t);
  double tilt = stepper_angle(&rig.axis[AXIS_TILT], t);
  trace("ping %.9f %.9f %.9f %.9f %.9f rotor %d %d", rig.base.x, rig.base.y,
        rig.base.heading, pan, tilt, rig.axis[0].rotor, rig.axis[1].rotor);
  fprintf(rig.kit_out, "ping %llu %.9f %.9f %.9f %.9f %.9f\n", (unsigned long long)t,
          rig.base.x, rig.base.y, rig.base.heading, pan, tilt);
  fflush(rig.kit_out);
  char answer[64];
  if (!fgets(answer, sizeof answer, stdin)) {
    stop = 1;  // the kit went away
    return -1;
  }
  double tof;
  if (sscanf(answer, "tof %lf", &tof) == 1 && tof >= 0) return tof;
  if (strncmp(answer, "none", 4) != 0)
    fprintf(stderr, "sonar_sim: the kit answered %.40s to a ping; taken as no echo\n",
            answer);
  return -1;
}

// Every 10 ms of AVR time: has the kit closed our standard input?  Has the
// host opened the port (then the board resets, between two instructions)?
static avr_cycle_count_t watch_kit(avr_t *avr, avr_cycle_count_t when, void *p) {
  (void)p;
  struct pollfd fd = {0, POLLIN, 0};
  if (poll(&fd, 1, 0) > 0) {
    int c = fgetc(stdin);
    if (c == EOF) stop = 1;
  }
  char events[4096] __attribute__((aligned(__alignof__(struct inotify_event))));
  ssize_t n;
  while (opened >= 0 && (n = read(opened, events, sizeof events)) > 0) {
    for (char *e = events; e < events + n;) {
      const struct inotify_event *ev = (const struct inotify_event *)e;
      if (ev->mask & IN_OPEN) {
        attached++;
        reset_due = 1;
      }
      if ((ev->mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) && attached > 0) attached--;
      e += sizeof *ev + ev->len;
    }
  }
  // While no host has the port open, what the firmware says goes to nobody:
  // drain it, so that a host opening the port never reads stale lines (and the
  // flush at the reset finds next to nothing to race with the host's read).
  char stale[256];
  while (attached == 0 && read(hold, stale, sizeof stale) > 0) {
  }
  return when + avr_usec_to_cycles(avr, 10000);
}

// uart_pty's timer that feeds the host's bytes to the UART: libsimavrparts
// exports it, simavr 1.6's header does not declare it.
avr_cycle_count_t uart_pty_flush_timer(avr_t *avr, avr_cycle_count_t when, void *param);

// The reset an Arduino Uno does when its port is opened (DTR): the firmware
// starts afresh (and says V); the base and the rotors stay where they are.
static void reset_board(uart_pty_t *pty) {
  avr_t *avr = rig.avr;
  tcflush(hold, TCIFLUSH);  // what the firmware said to nobody before the open
  avr_reset(avr);  // also drops every cycle timer: start ours again
  memset(rig.port, 0, sizeof rig.port);
  coils_changed();
  wheels_changed(avr, 0, NULL);
  rig.sonar.busy = 0;
  avr_raise_irq(rig.sonar.echo, 0);
  hcsr04_trig(&rig.sonar, 0);
  for (int a = 0; switches && a < 2; ++a) {  // the reset let go of the pins
    rig.home[a] = -1;
    switch_changed(a);
  }
  rig.line_len = 0;
  avr_cycle_timer_register(avr, avr_usec_to_cycles(avr, 10000), watch_kit, NULL);
  avr_cycle_timer_register(avr, avr_hz_to_cycles(avr, 1000), uart_pty_flush_timer, pty);
  resets++;
  trace("reset");
}

// simavr's own sleep callback waits on the wall clock to keep AVR time in
// step with it; the harness runs unpaced: a sleeping AVR skips straight to
// its next timer event.
static void no_pacing(avr_t *avr, avr_cycle_count_t how_long) {
  (void)avr;
  (void)how_long;
}

static void on_signal(int sig) {
  (void)sig;
  stop = 1;
}

static void usage(void) {
  fprintf(stderr, "usage: sonar_sim FIRMWARE.elf [--pose X Y HEADING] [--trace FILE] "
                  "[--for SECONDS] [--switches]\n");
  exit(2);
}

static double number(const char *s, const char *what) {
  char *end;
  double v = strtod(s, &end);
  if (*s == '\0' || *end != '\0' || v != v || v > 1e6 || v < -1e6) {
    fprintf(stderr, "sonar_sim: %s: not a number: %.40s\n", what, s);
    exit(2);
  }
  return v;
}

int main(int argc, char **argv) {
  const char *elf = NULL, *trace_path = NULL;
  double pose[3] = {0, 0, 0}, seconds = 0;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--pose") && i + 3 < argc) {
      for (int k = 0; k < 3; ++k) pose[k] = number(argv[++i], "--pose");
    } else if (!strcmp(argv[i], "--for") && i + 1 < argc) {
      seconds = number(argv[++i], "--for");
    } else if (!strcmp(argv[i], "--switches")) {
      switches = 1;
    } else if (!strcmp(argv[i], "--trace") && i + 1 < argc) {
      trace_path = argv[++i];
    } else if (argv[i][0] == '-' || elf) {
      usage();
    } else {
      elf = argv[i];
    }
  }
  if (!elf) usage();
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // the kit died: so do we
  // No SA_RESTART: a signal also ends a wait for the kit's answer.
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);
  signal(SIGPIPE, SIG_IGN);

  // Our standard output is the kit's pipe; simavr's messages go to stderr.
  int kit_fd = dup(1);
  dup2(2, 1);
  setvbuf(stdout, NULL, _IOLBF, 0);
  rig.kit_out = fdopen(kit_fd, "w");
  if (trace_path && !(rig.trace = fopen(trace_path, "w"))) {
    fprintf(stderr, "sonar_sim: %s: cannot write the trace: %s\n", trace_path,
            strerror(errno));
    return 2;
  }

  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (access(elf, R_OK) != 0 || elf_read_firmware(elf, &fw) != 0 || !fw.flashsize ||
      fw.flashsize > 32768) {
    fprintf(stderr, "sonar_sim: %s: cannot read the firmware (an AVR .elf)\n", elf);
    return 2;
  }
  avr_t *avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) return 2;
  avr_init(avr);
  avr->log = LOG_ERROR;
  avr->sleep = no_pacing;
  avr_load_firmware(avr, &fw);
  avr->frequency = F_CPU_HZ;
  rig.avr = avr;

  static uart_pty_t pty;
  uart_pty_init(avr, &pty);
  uart_pty_connect(&pty, '0');
  // Keep the terminal's other end open ourselves, so the port survives the
  // host closing and opening it again (kit rig doctor, then kit run).
  hold = open(pty.pty.slavename, O_RDWR | O_NOCTTY);
  if (hold < 0) {
    fprintf(stderr, "sonar_sim: %s: %s\n", pty.pty.slavename, strerror(errno));
    return 1;
  }
  struct termios tio;
  if (tcgetattr(hold, &tio) == 0) {
    cfmakeraw(&tio);
    tcsetattr(hold, TCSANOW, &tio);
  }
  fcntl(hold, F_SETFL, fcntl(hold, F_GETFL) | O_NONBLOCK);  // drained, never waited on
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          uart_out, NULL);
  opened = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (opened >= 0 && inotify_add_watch(opened, pty.pty.slavename,
                                        IN_OPEN | IN_CLOSE_WRITE | IN_CLOSE_NOWRITE) < 0) {
    close(opened);
    opened = -1;
  }
  if (opened < 0) fprintf(stderr, "sonar_sim: no inotify: the board will not reset on open\n");

  stepper_init(&rig.axis[AXIS_PAN], "pan", PAN_STEPS_PER_REV);
  stepper_init(&rig.axis[AXIS_TILT], "tilt", TILT_STEPS_PER_REV);
  base_init(&rig.base, pose[0], pose[1], pose[2], BASE_UM_PER_MS * 1e-3,
            (M_PI / 2) / (BASE_MS_PER_90DEG * 1e-3), BASE_PWM);
  for (char p = 'B'; p <= 'D'; ++p)
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(p), IOPORT_IRQ_REG_PORT),
                            port_written, (void *)(intptr_t)p);
  for (avr_io_addr_t a = R_TCCR1A; a <= R_OCR1BL + 1; ++a)
    if (a == R_TCCR1A || a >= R_OCR1AL)
      avr_register_io_write(avr, a, timer1_written, NULL);
  hcsr04_init(&rig.sonar, avr,
              avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(pin_port(PIN_ECHO)), pin_bit(PIN_ECHO)),
              ask_kit, NULL);
  for (int a = 0; switches && a < 2; ++a) {
    rig.home_pin[a] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(pin_port(home_pins[a])),
                                    pin_bit(home_pins[a]));
    rig.home[a] = -1;
    switch_changed(a);
  }
  avr_cycle_timer_register(avr, avr_usec_to_cycles(avr, 10000), watch_kit, NULL);

  fprintf(rig.kit_out, "port %s\n", pty.pty.slavename);
  fflush(rig.kit_out);

  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  int state = cpu_Running;
  avr_cycle_count_t end = seconds > 0 ? (avr_cycle_count_t)(seconds * F_CPU_HZ) : 0;
  while (!stop && state != cpu_Done && state != cpu_Crashed) {
    state = avr_run(avr);
    if (end && avr->cycle >= end) break;
    if (reset_due) {
      reset_due = 0;
      reset_board(&pty);
      state = cpu_Running;
    }
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  double wall = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  double avr_s = avr->cycle / (double)F_CPU_HZ;
  fprintf(stderr,
          "sonar_sim: %.1f s of AVR time in %.1f s (%.1fx), %u resets, %u pings, "
          "%u + %u stepper slips, %.3f m driven%s\n",
          avr_s, wall, wall > 0 ? avr_s / wall : 0.0, resets, rig.sonar.pings,
          rig.axis[0].slips, rig.axis[1].slips, rig.base.travelled,
          state == cpu_Crashed ? ", the firmware crashed" : "");
  if (rig.trace) fclose(rig.trace);
  // Not uart_pty_stop(): its thread may miss the signal meant to end it and
  // the join would wait for ever; exit() ends the thread and closes the pty.
  close(hold);
  exit(state == cpu_Crashed ? 1 : 0);
}
