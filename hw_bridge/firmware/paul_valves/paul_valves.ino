// paul_valves.ino - reference firmware for the hw_bridge valve protocol PV1.
//
// Seed 001's PAUL segment: an Arduino Uno opens each of the three bladders' inlet valve (1.5 bar
// supply) or exhaust valve for a signed time and reads the three stretch cords through an INA3221,
// for hw_bridge/paul.py over USB serial (115200 8N1). Protocol PV1 (hw_bridge/PROTOCOL.md), framed
// like RB1 (RB1Line.h: CRC-8/SMBUS, seq, NAK reasons):
//
//   PULSE <seq> <t_1> <t_2> <t_3>   signed ms: > 0 inlet open, < 0 exhaust open for |t|, each clamped
//                                   to +-T_MAX_MS; replaces running pulses; ACK echoes the times applied
//   READ <seq>                      ACK <seq> <IDLE|BUSY|ESTOP> <mv_1> <mv_2> <mv_3> (cord voltages)
//   VENT <seq>                      inlets shut, exhausts open for T_MAX_MS (the bladders deflate)
//   ESTOP <seq> / RESUME <seq>      VENT and latch (PULSE answered NAK ESTOP) / leave the latch
//   PING <seq>                      ACK <seq> PV1 3 <t_max_ms> <supply_mv>
//
// Safety behaviour of this sketch:
//   * a valve is never open longer than T_MAX_MS (the seed's 1000 ms "for safety reasons"), whatever
//     the host sends: times are clamped, and every opening ends by itself on millis(), so a host that
//     dies leaves at most one bounded pulse running (no watchdog is needed; the host vents on close);
//   * inlet and exhaust of a bladder are never open together; a new PULSE first shuts every valve;
//   * ESTOP vents and latches; at power-up every valve is shut before anything else;
//   * READ answers NAK SENSOR when the INA3221 does not answer: no made-up voltage is sent.
//
// Wiring assumed (the paper gives none): valve drivers (logic-level MOSFETs, HIGH = open) on
// INLET_PINS / EXHAUST_PINS; INA3221 at I2C address INA_ADDR, cord i on channel i, its bus voltage
// (register 2i, 8 mV per bit in bits 15..3) is the cord's divider voltage.

#include <Arduino.h>
#include <RB1Line.h>
#include <Wire.h>
#include <stdio.h>
#include <string.h>

// ---------------------------------------------------------------- configuration
const uint8_t N_BLADDERS = 3;
const uint8_t INLET_PINS[N_BLADDERS] = {2, 4, 6};
const uint8_t EXHAUST_PINS[N_BLADDERS] = {3, 5, 7};
const long T_MAX_MS = 1000;     // compiled-in longest opening; the host refuses a rig file asking for more
const long SUPPLY_MV = 24000;   // cord divider supply (seed: 24 V)
const uint8_t INA_ADDR = 0x40;
const unsigned long BAUD = 115200;

// ---------------------------------------------------------------- protocol
const char *const VERBS[] = {"PULSE", "READ", "VENT", "ESTOP", "RESUME", "PING"};
const rb1::Protocol PV1 = {VERBS, 6, "PULSE", 0, 255};

bool estopLatched = false;
int8_t openPin[N_BLADDERS];          // pin of the open valve of each bladder, -1: both shut
unsigned long openSince[N_BLADDERS];  // millis() when it opened
unsigned long openFor[N_BLADDERS];    // ms it stays open
rb1::Receiver receiver;

void shutAll() {
  for (uint8_t i = 0; i < N_BLADDERS; i++) {
    digitalWrite(INLET_PINS[i], LOW);
    digitalWrite(EXHAUST_PINS[i], LOW);
    openPin[i] = -1;
  }
}

// Opens bladder i's inlet (ms > 0) or exhaust (ms < 0) for |ms|; 0 leaves both shut.
void openValve(uint8_t i, long ms) {
  if (ms == 0) return;
  openPin[i] = (int8_t)(ms > 0 ? INLET_PINS[i] : EXHAUST_PINS[i]);
  openSince[i] = millis();
  openFor[i] = (unsigned long)(ms > 0 ? ms : -ms);
  digitalWrite(openPin[i], HIGH);
}

void ventAll() {
  shutAll();
  for (uint8_t i = 0; i < N_BLADDERS; i++) openValve(i, -T_MAX_MS);
}

void closeExpired() {
  for (uint8_t i = 0; i < N_BLADDERS; i++) {
    if (openPin[i] >= 0 && (unsigned long)(millis() - openSince[i]) >= openFor[i]) {
      digitalWrite(openPin[i], LOW);
      openPin[i] = -1;
    }
  }
}

bool busy() {
  for (uint8_t i = 0; i < N_BLADDERS; i++)
    if (openPin[i] >= 0) return true;
  return false;
}

// INA3221 bus voltage of channel ch (0..2) in mV; false when the chip does not answer.
bool cordMillivolts(uint8_t ch, long *mv) {
  Wire.beginTransmission(INA_ADDR);
  Wire.write((uint8_t)(2 + 2 * ch));
  if (Wire.endTransmission(false) != 0 || Wire.requestFrom(INA_ADDR, (uint8_t)2) != 2) return false;
  int hi = Wire.read(), lo = Wire.read();
  if (hi < 0 || lo < 0) return false;
  int16_t raw = (int16_t)(((uint16_t)hi << 8) | (uint16_t)lo);
  long v = (long)(raw >> 3) * 8;
  *mv = v < 0 ? 0 : v;
  return true;
}

void handlePulse(const rb1::Command &cmd) {
  if (cmd.nFields != N_BLADDERS) { rb1::sendNak(cmd.seq, "LEN"); return; }
  if (estopLatched) { rb1::sendNak(cmd.seq, "ESTOP"); return; }
  long ms[N_BLADDERS];
  char body[64];
  snprintf(body, sizeof(body), "ACK %u", cmd.seq);
  for (uint8_t i = 0; i < N_BLADDERS; i++) {
    rb1::parseInt5(cmd.fields[i], &ms[i]);  // the decoder checked the integers
    if (ms[i] > T_MAX_MS) ms[i] = T_MAX_MS;
    if (ms[i] < -T_MAX_MS) ms[i] = -T_MAX_MS;
    rb1::appendLong(body, sizeof(body), ms[i]);
  }
  shutAll();
  for (uint8_t i = 0; i < N_BLADDERS; i++) openValve(i, ms[i]);
  rb1::sendLine(body);
}

void handleRead(unsigned int seq) {
  char body[64];
  snprintf(body, sizeof(body), "ACK %u %s", seq, estopLatched ? "ESTOP" : (busy() ? "BUSY" : "IDLE"));
  for (uint8_t i = 0; i < N_BLADDERS; i++) {
    long mv;
    if (!cordMillivolts(i, &mv)) { rb1::sendNak(seq, "SENSOR"); return; }
    rb1::appendLong(body, sizeof(body), mv);
  }
  rb1::sendLine(body);
}

void handle(const rb1::Command &cmd) {
  if (!strcmp(cmd.verb, "PULSE")) {
    handlePulse(cmd);
  } else if (!strcmp(cmd.verb, "READ")) {
    handleRead(cmd.seq);
  } else if (!strcmp(cmd.verb, "VENT")) {
    ventAll();
    rb1::sendAck(cmd.seq);
  } else if (!strcmp(cmd.verb, "ESTOP")) {
    ventAll();
    estopLatched = true;
    rb1::sendAck(cmd.seq);
  } else if (!strcmp(cmd.verb, "RESUME")) {
    estopLatched = false;
    rb1::sendAck(cmd.seq);
  } else {  // PING
    char body[48];
    snprintf(body, sizeof(body), "ACK %u PV1 %u %ld %ld", cmd.seq, (unsigned int)N_BLADDERS, T_MAX_MS, SUPPLY_MV);
    rb1::sendLine(body);
  }
}

// ---------------------------------------------------------------- Arduino entry points
void setup() {
  for (uint8_t i = 0; i < N_BLADDERS; i++) {
    pinMode(INLET_PINS[i], OUTPUT);
    pinMode(EXHAUST_PINS[i], OUTPUT);
  }
  shutAll();
  Wire.begin();
  Serial.begin(BAUD);
}

void loop() {
  closeExpired();
  receiver.poll(PV1, handle);
  closeExpired();
}
