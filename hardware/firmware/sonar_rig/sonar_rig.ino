// Sonar rig firmware: an HC-SR04 (or a 40 kHz emitter/receiver pair) swept by
// two 28BYJ-48 steppers, pan (M2) and tilt (M1), on an Arduino Uno; optional
// drive motors.  Protocol: hardware/PROTOCOL.md.  Wiring: hardware/README.md.
//
// The protocol (protocol.cpp) and the rig's behaviour (rig_core.cpp) are plain
// C++ shared with the host test build; this file only binds them to the pins.
#include <Arduino.h>
#include <avr/sleep.h>

#include "config.h"
#include "protocol.h"
#include "rig_core.h"

static const RigConfig CONFIG = {
    {PAN_STEPS_PER_REV, TILT_STEPS_PER_REV}, {PAN_RATE, TILT_RATE},
    {PAN_MIN, TILT_MIN}, {PAN_MAX, TILT_MAX}, HAVE_BASE, HAVE_HOME_SWITCHES,
    COUNTER_NS, PERIOD_MS,
    HAVE_BASE ? BASE_UM_PER_MS * 1000L : 0L,
    HAVE_BASE ? 90000L * 1000L / BASE_MS_PER_90DEG : 0L, SETTLE_MS};

// Half-step sequence of a unipolar 28BYJ-48 through a ULN2003.
static const uint8_t HALF_STEPS[8] = {0b0001, 0b0011, 0b0010, 0b0110,
                                      0b0100, 0b1100, 0b1000, 0b1001};
static uint8_t phase[2] = {0, 0};

static const uint8_t *axis_pins(uint8_t axis) {
  return axis == AXIS_PAN ? PAN_PINS : TILT_PINS;
}

static void coils(uint8_t axis, uint8_t pattern) {
  const uint8_t *pins = axis_pins(axis);
  for (uint8_t i = 0; i < 4; ++i) digitalWrite(pins[i], (pattern >> i) & 1);
}

static uint32_t hw_micros(void) { return micros(); }

static void hw_write(const char *s, uint8_t n) { Serial.write((const uint8_t *)s, n); }

static void hw_step(uint8_t axis, int8_t dir) {
  phase[axis] = (uint8_t)((phase[axis] + (dir > 0 ? 1 : 7)) & 7);
  coils(axis, HALF_STEPS[phase[axis]]);
}

static void hw_release(uint8_t axis) { coils(axis, 0); }

static uint8_t hw_at_home(uint8_t axis) {
  return digitalRead(axis == AXIS_PAN ? PIN_PAN_HOME : PIN_TILT_HOME) == LOW;
}

static uint32_t hw_echo_us(void) {
  digitalWrite(PIN_TRIG, LOW);
  delayMicroseconds(2);
  digitalWrite(PIN_TRIG, HIGH);  // a 10 us trigger: the module sends its burst
  delayMicroseconds(10);
  digitalWrite(PIN_TRIG, LOW);
  uint32_t us = pulseInLong(PIN_ECHO, HIGH, ECHO_TIMEOUT_US);  // 0 on timeout
  return us >= ECHO_MAX_US ? 0 : us;                        // 0: no echo
}

// Sleep until the next interrupt: the clock's 1 ms tick, or a serial byte in
// or out.  Nothing the rig does needs a finer clock than that tick (steps
// come every 2.5 ms), and an idle Uno draws less from a base's battery.
static void nap(void) {
  set_sleep_mode(SLEEP_MODE_IDLE);
  noInterrupts();
  if (Serial.available() > 0) {  // a byte came in since loop() looked
    interrupts();
    return;
  }
  sleep_enable();
  interrupts();  // SLEEP runs before any interrupt now pending is served
  sleep_cpu();
  sleep_disable();
}

static void wheels(int8_t left, int8_t right, uint32_t ms) {
#if BASE_DUAL_INPUT  // A high: forward, B high: backward, both low: brake
  digitalWrite(PIN_LEFT_PWM, left > 0 ? HIGH : LOW);
  digitalWrite(PIN_LEFT_DIR, left < 0 ? HIGH : LOW);
  digitalWrite(PIN_RIGHT_PWM, right > 0 ? HIGH : LOW);
  digitalWrite(PIN_RIGHT_DIR, right < 0 ? HIGH : LOW);
  delay(ms);
  digitalWrite(PIN_LEFT_PWM, LOW);
  digitalWrite(PIN_LEFT_DIR, LOW);
  digitalWrite(PIN_RIGHT_PWM, LOW);
  digitalWrite(PIN_RIGHT_DIR, LOW);
#else  // PWM + DIR
  digitalWrite(PIN_LEFT_DIR, left > 0 ? HIGH : LOW);
  digitalWrite(PIN_RIGHT_DIR, right > 0 ? HIGH : LOW);
  analogWrite(PIN_LEFT_PWM, BASE_PWM);
  analogWrite(PIN_RIGHT_PWM, BASE_PWM);
  for (uint32_t t0 = millis(); millis() - t0 < ms;) nap();
  analogWrite(PIN_LEFT_PWM, 0);
  analogWrite(PIN_RIGHT_PWM, 0);
#endif
}

static int32_t hw_drive(int32_t um) {
  int8_t dir = um >= 0 ? 1 : -1;
  uint32_t ms = (uint32_t)((um >= 0 ? um : -um) / BASE_UM_PER_MS);
  wheels(dir, dir, ms);
  return dir * (int32_t)(ms * BASE_UM_PER_MS);
}

static int32_t hw_turn(int32_t mdeg) {
  int8_t dir = mdeg >= 0 ? 1 : -1;  // counter-clockwise: left wheel back
  uint32_t ms = (uint32_t)((int64_t)(mdeg >= 0 ? mdeg : -mdeg) * BASE_MS_PER_90DEG / 90000);
  wheels(-dir, dir, ms);
  return dir * (int32_t)((int64_t)ms * 90000 / BASE_MS_PER_90DEG);
}

static const RigHardware HARDWARE = {hw_micros, hw_write,  hw_step,  hw_release,
                                     hw_at_home, hw_echo_us, hw_drive, hw_turn};
static RigState rig;

void setup() {
  for (uint8_t i = 0; i < 4; ++i) {
    pinMode(PAN_PINS[i], OUTPUT);
    pinMode(TILT_PINS[i], OUTPUT);
  }
  pinMode(PIN_PAN_HOME, INPUT_PULLUP);
  pinMode(PIN_TILT_HOME, INPUT_PULLUP);
  pinMode(PIN_TRIG, OUTPUT);
  pinMode(PIN_ECHO, INPUT);
  pinMode(PIN_LEFT_PWM, OUTPUT);
  pinMode(PIN_RIGHT_PWM, OUTPUT);
  pinMode(PIN_LEFT_DIR, OUTPUT);
  pinMode(PIN_RIGHT_DIR, OUTPUT);
  pinMode(PIN_LED, OUTPUT);
  Serial.begin(RIG_BAUD);
  rig_init(&rig, &CONFIG, &HARDWARE, RIG_MODEL, RIG_FIRMWARE);
  rig_hello(&rig);  // the host may read this after the reset the port open caused
}

void loop() {
  while (Serial.available() > 0) rig_receive(&rig, (char)Serial.read());
  rig_poll(&rig);
  digitalWrite(PIN_LED, rig_idle(&rig) ? LOW : HIGH);
  nap();
}
