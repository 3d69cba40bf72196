// dtpm_controller.ino - reference firmware for the hw_bridge servo controller protocol DT1.
//
// Seed 002's scissor DTPM: an STM32 (Arduino core, e.g. a Nucleo or a "Blue Pill") drives the two
// DHPS 380 servos by PWM, reads their 12-bit magnetic encoders and the AR-DN332 gravity sensor
// (0-350 g), and talks to hw_bridge/dtpm.py over USB serial (115200 8N1). Protocol DT1
// (hw_bridge/PROTOCOL.md), framed like RB1 (RB1Line.h: CRC-8/SMBUS, seq, NAK reasons):
//
//   PWM <seq> <us_1> <us_2>   pulse widths (us), each clamped to MIN_US..MAX_US; ACK echoes them
//   READ <seq>                ACK <seq> <IDLE|RUN|ESTOP> <enc_1> <enc_2> <load_dg>
//   PING <seq>                ACK <seq> DT1 2 <min_1> <min_2> <max_1> <max_2> <counts_per_rev>
//   ESTOP <seq>               servo outputs off and latched: PWM answered NAK ESTOP until RESUME
//   RESUME <seq>              leave the latch; the outputs stay off until the next PWM
//
// Safety behaviour of this sketch:
//   * every pulse width is clamped to MIN_US..MAX_US below (the seed's 1100-1700 us, eq. (8):
//     65 deg to 5 deg), whatever the host sends; a PWM is applied only when the whole line is valid;
//   * no watchdog, on purpose: without commands the servos HOLD the last pulse widths. A scissor
//     whose servos go limp folds under its payload, so holding is the safe state (PROTOCOL.md);
//   * ESTOP detaches both servos (no pulses) and latches; at power-up no pulses are sent until the
//     host's first PWM (the host commands the home pose on reset).
//
// Wiring assumed (the paper gives none): servo signals on SERVO_PINS; each encoder in analogue-output
// mode (0..VDD over one turn) on ENC_PINS, read by the STM32's 12-bit ADC, so one ADC count is one
// encoder count of 4096 per turn; the AR-DN332 module's analogue output (0..VDD for 0..350 g) on
// LOAD_PIN.

#include <Arduino.h>
#include <RB1Line.h>
#include <Servo.h>
#include <stdio.h>
#include <string.h>

// ---------------------------------------------------------------- configuration
const uint8_t N_SERVOS = 2;
const uint8_t SERVO_PINS[N_SERVOS] = {9, 10};
const uint8_t ENC_PINS[N_SERVOS] = {A0, A1};
const uint8_t LOAD_PIN = A2;
// Compiled-in limits in us; the host refuses a rig file asking for more.
const long MIN_US[N_SERVOS] = {1100, 1100};
const long MAX_US[N_SERVOS] = {1700, 1700};
const long COUNTS_PER_REV = 4096;  // 12-bit encoders = 12-bit ADC
const long ADC_TOP = 4095;
const long LOAD_FULL_SCALE_DG = 3500;  // 350 g in 0.1 g
const unsigned long BAUD = 115200;

// ---------------------------------------------------------------- protocol
const char *const VERBS[] = {"PWM", "READ", "PING", "ESTOP", "RESUME"};
const rb1::Protocol DT1 = {VERBS, 5, "PWM", 0, 255};

enum State { IDLE, RUN, ESTOP_LATCHED };

Servo servo[N_SERVOS];
State state = IDLE;
rb1::Receiver receiver;

const char *stateName() {
  switch (state) {
    case RUN: return "RUN";
    case ESTOP_LATCHED: return "ESTOP";
    default: return "IDLE";
  }
}

void outputsOff() {
  for (uint8_t i = 0; i < N_SERVOS; i++) servo[i].detach();
}

void handlePwm(const rb1::Command &cmd) {
  if (cmd.nFields != N_SERVOS) { rb1::sendNak(cmd.seq, "LEN"); return; }
  if (state == ESTOP_LATCHED) { rb1::sendNak(cmd.seq, "ESTOP"); return; }
  char body[64];
  snprintf(body, sizeof(body), "ACK %u", cmd.seq);
  for (uint8_t i = 0; i < N_SERVOS; i++) {
    long us;
    rb1::parseInt5(cmd.fields[i], &us);  // the decoder checked the integers
    if (us < MIN_US[i]) us = MIN_US[i];
    if (us > MAX_US[i]) us = MAX_US[i];
    if (!servo[i].attached()) servo[i].attach(SERVO_PINS[i]);
    servo[i].writeMicroseconds((int)us);
    rb1::appendLong(body, sizeof(body), us);
  }
  state = RUN;
  rb1::sendLine(body);
}

void handleRead(unsigned int seq) {
  char body[64];
  snprintf(body, sizeof(body), "ACK %u %s", seq, stateName());
  for (uint8_t i = 0; i < N_SERVOS; i++) rb1::appendLong(body, sizeof(body), (long)analogRead(ENC_PINS[i]) % COUNTS_PER_REV);
  long raw = analogRead(LOAD_PIN);
  long dg = (raw * LOAD_FULL_SCALE_DG + ADC_TOP / 2) / ADC_TOP;
  if (dg < 0) dg = 0;
  if (dg > LOAD_FULL_SCALE_DG) dg = LOAD_FULL_SCALE_DG;
  rb1::appendLong(body, sizeof(body), dg);
  rb1::sendLine(body);
}

void handlePing(unsigned int seq) {
  char body[64];
  snprintf(body, sizeof(body), "ACK %u DT1 %u", seq, (unsigned int)N_SERVOS);
  for (uint8_t i = 0; i < N_SERVOS; i++) rb1::appendLong(body, sizeof(body), MIN_US[i]);
  for (uint8_t i = 0; i < N_SERVOS; i++) rb1::appendLong(body, sizeof(body), MAX_US[i]);
  rb1::appendLong(body, sizeof(body), COUNTS_PER_REV);
  rb1::sendLine(body);
}

void handle(const rb1::Command &cmd) {
  if (!strcmp(cmd.verb, "PWM")) {
    handlePwm(cmd);
  } else if (!strcmp(cmd.verb, "READ")) {
    handleRead(cmd.seq);
  } else if (!strcmp(cmd.verb, "PING")) {
    handlePing(cmd.seq);
  } else if (!strcmp(cmd.verb, "ESTOP")) {
    outputsOff();
    state = ESTOP_LATCHED;
    rb1::sendAck(cmd.seq);
  } else {  // RESUME
    if (state == ESTOP_LATCHED) state = IDLE;
    rb1::sendAck(cmd.seq);
  }
}

// ---------------------------------------------------------------- Arduino entry points
void setup() {
  outputsOff();
  analogReadResolution(12);
  Serial.begin(BAUD);
}

void loop() { receiver.poll(DT1, handle); }
