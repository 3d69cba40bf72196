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
// CRC-8/SMBUS (poly 0x07, init 0) over the bytes before " *", two upper-case hex digits.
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

// ---------------------------------------------------------------- protocol constants
const char PROTOCOL_VERSION[] = "RB1";
const size_t MAX_LINE = 256;        // bytes including '\n', as MAX_LINE_BYTES on the host
const long MAX_ABS_MBAR = 99999L;

enum State { VENTED, RUN, WDOG, ESTOP_LATCHED };

char rxLine[MAX_LINE + 1];
size_t rxLen = 0;
bool rxOverflow = false;
long setpoint[N_CHANNELS];
State state = VENTED;
unsigned long lastValidMs = 0;

// ---------------------------------------------------------------- helpers
uint8_t crc8(const char *data, size_t n) {
  uint8_t crc = 0;
  for (size_t i = 0; i < n; i++) {
    crc ^= (uint8_t)data[i];
    for (uint8_t b = 0; b < 8; b++) {
      crc = (crc & 0x80) ? (uint8_t)((crc << 1) ^ 0x07) : (uint8_t)(crc << 1);
    }
  }
  return crc;
}

void sendLine(const char *body) {
  char tail[6];
  snprintf(tail, sizeof(tail), " *%02X", crc8(body, strlen(body)));
  Serial.print(body);
  Serial.print(tail);
  Serial.print('\n');
}

void sendNak(unsigned int seq, const char *reason) {
  char body[32];
  snprintf(body, sizeof(body), "NAK %u %s", seq, reason);
  sendLine(body);
}

void sendAck(unsigned int seq) {
  char body[16];
  snprintf(body, sizeof(body), "ACK %u", seq);
  sendLine(body);
}

// Appends " <value>" to body; returns false when it does not fit.
bool appendLong(char *body, size_t size, long value) {
  size_t len = strlen(body);
  int n = snprintf(body + len, size - len, " %ld", value);
  return n > 0 && (size_t)n < size - len;
}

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

bool isDigits(const char *s, size_t maxLen) {
  size_t n = strlen(s);
  if (n == 0 || n > maxLen) return false;
  for (size_t i = 0; i < n; i++) {
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}

// Parses "-?[0-9]{1,5}"; false on anything else.
bool parseMbar(const char *s, long *out) {
  bool neg = (s[0] == '-');
  const char *digits = neg ? s + 1 : s;
  if (!isDigits(digits, 5)) return false;
  long v = atol(digits);
  if (v > MAX_ABS_MBAR) return false;
  *out = neg ? -v : v;
  return true;
}

// Seq of a damaged line, 0 when unreadable (the host then matches on the NAK alone).
unsigned int bestEffortSeq(const char *line) {
  const char *sp = strchr(line, ' ');
  if (sp == NULL) return 0;
  char tok[6];
  size_t n = 0;
  for (const char *p = sp + 1; *p >= '0' && *p <= '9' && n < 5; p++) tok[n++] = *p;
  tok[n] = '\0';
  if (n == 0) return 0;
  long v = atol(tok);
  return (v >= 0 && v <= 65535L) ? (unsigned int)v : 0;
}

// ---------------------------------------------------------------- commands
void handleSet(unsigned int seq, char **fields, uint8_t nFields) {
  if (nFields != N_CHANNELS) { sendNak(seq, "LEN"); return; }
  if (state == ESTOP_LATCHED) { sendNak(seq, "ESTOP"); return; }
  long values[N_CHANNELS];
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) {
    if (!parseMbar(fields[ch], &values[ch])) { sendNak(seq, "SYNTAX"); return; }
  }
  char body[MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u", seq);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) {
    setpoint[ch] = clampMbar(values[ch], ch);
    appendLong(body, sizeof(body), setpoint[ch]);
  }
  writeOutputs();
  state = RUN;
  sendLine(body);
}

void handlePing(unsigned int seq) {
  char body[MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u %s %u %lu", seq, PROTOCOL_VERSION, (unsigned int)N_CHANNELS, WATCHDOG_MS);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) appendLong(body, sizeof(body), MIN_MBAR[ch]);
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) appendLong(body, sizeof(body), MAX_MBAR[ch]);
  sendLine(body);
}

void handleStatus(unsigned int seq) {
  char body[MAX_LINE];
  snprintf(body, sizeof(body), "ACK %u %s", seq, stateName());
  for (uint8_t ch = 0; ch < N_CHANNELS; ch++) appendLong(body, sizeof(body), measuredMbar(ch));
  sendLine(body);
}

void processLine(char *line) {
  size_t len = strlen(line);
  if (len > 0 && line[len - 1] == '\r') line[--len] = '\0';
  for (size_t i = 0; i < len; i++) {
    if (line[i] < 0x20 || line[i] > 0x7E) { sendNak(bestEffortSeq(line), "FRAME"); return; }
  }
  // Split off the checksum field: the last " *".
  char *star = NULL;
  for (size_t i = len; i >= 2; i--) {
    if (line[i - 1] == '*' && line[i - 2] == ' ') { star = line + i - 2; break; }
  }
  if (star == NULL || strlen(star) != 4) { sendNak(bestEffortSeq(line), "FRAME"); return; }
  char *crcText = star + 2;
  for (uint8_t i = 0; i < 2; i++) {
    char c = crcText[i];
    if (!((c >= '0' && c <= '9') || (c >= 'A' && c <= 'F'))) { sendNak(bestEffortSeq(line), "FRAME"); return; }
  }
  *star = '\0';
  if ((uint8_t)strtoul(crcText, NULL, 16) != crc8(line, strlen(line))) {
    sendNak(bestEffortSeq(line), "CRC");
    return;
  }
  unsigned int guessSeq = bestEffortSeq(line);
  // Tokens separated by single spaces.
  char *tokens[2 + N_CHANNELS + 1];
  uint8_t nTokens = 0;
  char *p = line;
  while (true) {
    char *sp = strchr(p, ' ');
    if (sp != NULL) *sp = '\0';
    if (*p == '\0' || nTokens >= sizeof(tokens) / sizeof(tokens[0])) {
      sendNak(guessSeq, *p == '\0' ? "SYNTAX" : "LEN");
      return;
    }
    tokens[nTokens++] = p;
    if (sp == NULL) break;
    p = sp + 1;
  }
  if (nTokens < 2 || !isDigits(tokens[1], 5) || atol(tokens[1]) > 65535L) { sendNak(0, "SYNTAX"); return; }
  unsigned int seq = (unsigned int)atol(tokens[1]);
  const char *verb = tokens[0];
  uint8_t nFields = nTokens - 2;
  bool knownVerb = !strcmp(verb, "SET") || !strcmp(verb, "VENT") || !strcmp(verb, "ESTOP") ||
                   !strcmp(verb, "RESUME") || !strcmp(verb, "PING") || !strcmp(verb, "STATUS");
  if (!knownVerb) { sendNak(seq, "VERB"); return; }
  if (strcmp(verb, "SET") != 0 && nFields != 0) { sendNak(seq, "SYNTAX"); return; }

  lastValidMs = millis();  // any valid line feeds the watchdog
  if (!strcmp(verb, "SET")) {
    handleSet(seq, tokens + 2, nFields);
  } else if (!strcmp(verb, "VENT")) {
    ventAll();
    if (state != ESTOP_LATCHED) state = VENTED;
    sendAck(seq);
  } else if (!strcmp(verb, "ESTOP")) {
    ventAll();
    state = ESTOP_LATCHED;
    sendAck(seq);
  } else if (!strcmp(verb, "RESUME")) {
    if (state == ESTOP_LATCHED) state = VENTED;
    sendAck(seq);
  } else if (!strcmp(verb, "PING")) {
    handlePing(seq);
  } else {
    handleStatus(seq);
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
  while (Serial.available() > 0) {
    char c = (char)Serial.read();
    if (c == '\n') {
      if (rxOverflow) {
        sendNak(0, "FRAME");
      } else {
        rxLine[rxLen] = '\0';
        processLine(rxLine);
      }
      rxLen = 0;
      rxOverflow = false;
    } else if (rxLen < MAX_LINE - 1) {
      rxLine[rxLen++] = c;
    } else {
      rxOverflow = true;
    }
  }
  if (state == RUN && (unsigned long)(millis() - lastValidMs) > WATCHDOG_MS) {
    ventAll();
    state = WDOG;
  }
}
