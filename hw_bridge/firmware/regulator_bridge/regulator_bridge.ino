// regulator_bridge.ino - reference firmware for the hw_bridge regulator protocol RB1.
//
// Drives N analogue pressure regulators (seed 000: Hoerbiger Tecno Basic,
// 0-1.8 bar, on an Arduino Uno R4; seed 004: Festo VEAB on 2 bar supply, on an
// Arduino Uno) from lines sent by hw_bridge/regulator.py. The protocol is
// specified in hw_bridge/PROTOCOL.md; in short:
//
//   host:   SET <seq> <p1_mbar> ... <pN_mbar> *<crc8>\n   VENT|ESTOP|RESUME|PING|STATUS <seq> *<crc8>\n
//   device: ACK <seq> [fields] *<crc8>\n                 NAK <seq> <reason> *<crc8>\n
//
// CRC-8/SMBUS (poly 0x07, init 0) over the bytes before " *", two upper-case hex digits. The
// framing (checks, NAK CRC/FRAME/SYNTAX/VERB) is the RB1Line library's (../libraries/RB1Line),
// shared with the DT1 and PV1 sketches.
//
// Safety behaviour of this sketch:
//   * every setpoint is clamped to MIN_MBAR..MAX_MBAR below, whatever the host sends;
//   * a SET is applied only when the whole line is valid (all channels at once);
//   * no valid line for WATCHDOG_MS while pressurised -> all channels vented (state WDOG);
//   * ESTOP vents and latches: SET is answered NAK ESTOP until RESUME;
//   * outputs are driven to 0 (vent) before anything else at power-up.
//
// Output path: PWM pin -> RC low-pass -> 0-10 V amplifier -> regulator setpoint input.
// Feedback: regulator analogue output (0-10 V) -> divider to 0-5 V -> analogue pin.
// 0 V setpoint makes both regulator types exhaust to atmosphere, which is "vent".

#include <Arduino.h>
#include <RB1Line.h>
#include <stdio.h>
#include <string.h>

// ---------------------------------------------------------------- configuration
// As built: the seed 000 rig (hw_bridge/rigs/korn2026.yaml). For the seed 004 rig
// (hw_bridge/rigs/fiberspa.yaml) set N_CHANNELS = 3, the first three pins and MAX_MBAR = 400.
const uint8_t N_CHANNELS = 6;
const uint8_t OUT_PINS[N_CHANNELS] = {3, 5, 6, 9, 10, 11};
const uint8_t IN_PINS[N_CHANNELS] = {A0, A1, A2, A3, A4, A5};
// Compiled-in limits in mbar; the host refuses a rig file asking for more.
const long MIN_MBAR[N_CHANNELS] = {0, 0, 0, 0, 0, 0};
const long MAX_MBAR[N_CHANNELS] = {1600, 1600, 1600, 1600, 1600, 1600};
// Setpoint (mbar) that corresponds to a full-scale (10 V) output / feedback signal.
const long FULL_SCALE_MBAR = 1800;
const unsigned long WATCHDOG_MS = 1000;
const unsigned long BAUD = 115200;

#if defined(ARDUINO_ARCH_RENESAS)  // Uno R4: 12-bit PWM, 14-bit ADC
const uint8_t PWM_BITS = 12;
const uint8_t ADC_BITS = 14;
#else                              // classic Uno: 8-bit PWM, 10-bit ADC
const uint8_t PWM_BITS = 8;
const uint8_t ADC_BITS = 10;
#endif

// ---------------------------------------------------------------- protocol
const char PROTOCOL_VERSION[] = "RB1";
const char *const VERBS[] = {"SET", "VENT", "ESTOP", "RESUME", "PING", "STATUS"};
const rb1::Protocol RB1 = {VERBS, 6, "SET", 1, 16};  // SET carries 1..16 pressures on the wire

enum State { VENTED, RUN, WDOG, ESTOP_LATCHED };

long setpoint[N_CHANNELS];
State state = VENTED;
unsigned long lastValidMs = 0;
rb1::Receiver receiver;

// ---------------------------------------------------------------- helpers
const char *stateName() {
  switch (state) {
    case RUN: return "RUN";
    case WDOG: return "WDOG";
    case ESTOP_LATCHED: return "ESTOP";
    default: return "VENTED";
  }
}

long clampMbar(long v, uint8_t ch) {
  if (v < MIN_MBAR[ch]) return MIN_MBAR[ch];
  if (v > MAX_MBAR[ch]) return MAX_MBAR[ch];
  return v;
}

void writeOutputs() {
  const long top = (1L << PWM_BITS) - 1;
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) {
    long v = setpoint[ch] < 0 ? 0 : setpoint[ch];
    long duty = (v * top + FULL_SCALE_MBAR / 2) / FULL_SCALE_MBAR;
    if (duty > top) duty = top;
    analogWrite(OUT_PINS[ch], (int)duty);
  }
}

void ventAll() {
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) setpoint[ch] = 0;
  writeOutputs();
}

long measuredMbar(uint8_t ch) {
  const long top = (1L << ADC_BITS) - 1;
  long raw = analogRead(IN_PINS[ch]);
  return (raw * FULL_SCALE_MBAR + top / 2) / top;
}

// ---------------------------------------------------------------- commands
void handleSet(const rb1::Command &cmd) {
  if (cmd.nFields != N_CHANNELS) { rb1::sendNak(cmd.seq, "LEN"); return; }
  if (state == ESTOP_LATCHED) { rb1::sendNak(cmd.seq, "ESTOP"); return; }
  char body[rb1::MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u", cmd.seq);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) {
    long v;
    rb1::parseInt5(cmd.fields[ch], &v);  // the decoder checked the integers
    setpoint[ch] = clampMbar(v, ch);
    rb1::appendLong(body, sizeof(body), setpoint[ch]);
  }
  writeOutputs();
  state = RUN;
  rb1::sendLine(body);
}

void handlePing(unsigned int seq) {
  char body[rb1::MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u %s %u %lu", seq, PROTOCOL_VERSION, (unsigned int)N_CHANNELS, WATCHDOG_MS);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) rb1::appendLong(body, sizeof(body), MIN_MBAR[ch]);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) rb1::appendLong(body, sizeof(body), MAX_MBAR[ch]);
  rb1::sendLine(body);
}

void handleStatus(unsigned int seq) {
  char body[rb1::MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u %s", seq, stateName());
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) rb1::appendLong(body, sizeof(body), measuredMbar(ch));
  rb1::sendLine(body);
}

void handle(const rb1::Command &cmd) {
  lastValidMs = millis();  // any valid line feeds the watchdog
  if (!strcmp(cmd.verb, "SET")) {
    handleSet(cmd);
  } else if (!strcmp(cmd.verb, "VENT")) {
    ventAll();
    if (state != ESTOP_LATCHED) state = VENTED;
    rb1::sendAck(cmd.seq);
  } else if (!strcmp(cmd.verb, "ESTOP")) {
    ventAll();
    state = ESTOP_LATCHED;
    rb1::sendAck(cmd.seq);
  } else if (!strcmp(cmd.verb, "RESUME")) {
    if (state == ESTOP_LATCHED) state = VENTED;
    rb1::sendAck(cmd.seq);
  } else if (!strcmp(cmd.verb, "PING")) {
    handlePing(cmd.seq);
  } else {
    handleStatus(cmd.seq);
  }
}

// ---------------------------------------------------------------- Arduino entry points
void setup() {
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) {
    pinMode(OUT_PINS[ch], OUTPUT);
    setpoint[ch] = 0;
  }
#if defined(ARDUINO_ARCH_RENESAS)
  analogWriteResolution(PWM_BITS);
  analogReadResolution(ADC_BITS);
#endif
  ventAll();
  Serial.begin(BAUD);
  lastValidMs = millis();
}

void loop() {
  receiver.poll(RB1, handle);
  if (state == RUN && (unsigned long)(millis() - lastValidMs) > WATCHDOG_MS) {
    ventAll();
    state = WDOG;
  }
}
