// slgui trigger firmware: synchronised camera/projector pulse trains (thesis 5.2.3, 6.1).
// Board: Digilent chipKIT Max32 (PIC32MX795F512, 80 MHz) or any Arduino-compatible board.
// Serial protocol v1: see PROTOCOL.md in this folder. Every command gets one reply line.
//
// Timing: edges are scheduled against micros() in loop(); between edges the loop polls
// the serial port without blocking, so a pulse edge is late by at most one loop pass
// (a few microseconds on the Max32). Pulse widths are exact to digitalWrite() latency.

#include <Arduino.h>

#define FW_VERSION "1.0.0"
#define PROTO_VERSION 1
#define BOARD_NAME "chipKIT-Max32"
#define SERIAL_NO "SN0001"

const int PIN_CAM = 3;
const int PIN_PROJ = 5;
const int PIN_START = 2;
const int PIN_LED = 13;

const unsigned long WIDTH_MIN = 1, WIDTH_MAX = 100000UL;
const unsigned long PERIOD_MIN = 100, PERIOD_MAX = 10000000UL;
const unsigned long COUNT_MAX = 1000000000UL;
const int LINE_MAX = 63;

enum State { IDLE, ARMED, RUNNING, DONE };
const char *STATE_NAMES[] = {"IDLE", "ARMED", "RUNNING", "DONE"};

unsigned long g_width = 10, g_period = 6250, g_count = 0, g_delay = 0;
State g_state = IDLE;
unsigned long g_sent = 0;
int g_last_error = 0;
unsigned long g_next_rise = 0;   // micros() of the next camera rising edge
bool g_cam_high = false, g_proj_high = false, g_proj_pending = false;
unsigned long g_rise_at = 0;     // micros() of the current pulse's camera rising edge
int g_start_prev = LOW;

char g_line[LINE_MAX + 1];
int g_len = 0;
bool g_overflow = false;

// ---------------------------------------------------------------------------------------
void reply_ok() { Serial.print("OK\n"); }

void reply_value(unsigned long v) {
  Serial.print("OK ");
  Serial.print(v);
  Serial.print("\n");
}

void reply_error(int code, const char *text) {
  g_last_error = code;
  Serial.print("ERR ");
  Serial.print(code);
  Serial.print(" ");
  Serial.print(text);
  Serial.print("\n");
}

// strict decimal parse: 1..10 digits, nothing else; returns false on bad input
bool parse_ulong(const char *s, unsigned long *out) {
  if (s == 0 || *s == 0) return false;
  unsigned long long v = 0;
  int n = 0;
  for (; *s; ++s, ++n) {
    if (*s < '0' || *s > '9' || n >= 10) return false;
    v = v * 10 + (unsigned long long)(*s - '0');
  }
  if (v > 4294967295ULL) return false;
  *out = (unsigned long)v;
  return true;
}

void outputs_low() {
  digitalWrite(PIN_CAM, LOW);
  digitalWrite(PIN_PROJ, LOW);
  g_cam_high = g_proj_high = g_proj_pending = false;
}

void start_train() {
  outputs_low();
  g_sent = 0;
  g_state = RUNNING;
  g_next_rise = micros();
  digitalWrite(PIN_LED, HIGH);
}

void stop_train(State next) {
  outputs_low();
  g_state = next;
  digitalWrite(PIN_LED, LOW);
}

bool busy() { return g_state == ARMED || g_state == RUNNING; }

// set one configuration value after checking state and ranges (replies OK or ERR)
void set_config(const char *cmd, const char *arg) {
  unsigned long v;
  if (!parse_ulong(arg, &v)) { reply_error(2, "bad argument"); return; }
  if (busy()) { reply_error(4, "busy"); return; }
  if (strcmp(cmd, "WIDTH") == 0) {
    if (v < WIDTH_MIN || v > WIDTH_MAX) { reply_error(3, "out of range"); return; }
    if (v >= g_period) { reply_error(6, "width >= period"); return; }
    if (g_delay > g_period - v) { reply_error(7, "delay too large"); return; }
    g_width = v;
  } else if (strcmp(cmd, "PERIOD") == 0) {
    if (v < PERIOD_MIN || v > PERIOD_MAX) { reply_error(3, "out of range"); return; }
    if (g_width >= v) { reply_error(6, "width >= period"); return; }
    if (g_delay > v - g_width) { reply_error(7, "delay too large"); return; }
    g_period = v;
  } else if (strcmp(cmd, "COUNT") == 0) {
    if (v > COUNT_MAX) { reply_error(3, "out of range"); return; }
    g_count = v;
  } else {  // DELAY
    if (v > g_period - g_width) { reply_error(7, "delay too large"); return; }
    g_delay = v;
  }
  reply_ok();
}

void handle_line(char *line) {
  for (char *p = line; *p; ++p)
    if (*p >= 'a' && *p <= 'z') *p = *p - 'a' + 'A';
  char *cmd = line;
  while (*cmd == ' ') ++cmd;
  char *arg = cmd;
  while (*arg && *arg != ' ') ++arg;
  if (*arg) { *arg++ = 0; while (*arg == ' ') ++arg; }
  char *extra = arg;
  while (*extra && *extra != ' ') ++extra;
  bool has_extra = false;
  if (*extra) { *extra++ = 0; while (*extra == ' ') ++extra; has_extra = *extra != 0; }
  bool has_arg = *arg != 0;

  bool is_set = strcmp(cmd, "WIDTH") == 0 || strcmp(cmd, "PERIOD") == 0 ||
                strcmp(cmd, "COUNT") == 0 || strcmp(cmd, "DELAY") == 0;
  if (is_set) {
    if (!has_arg || has_extra) { reply_error(2, "bad argument"); return; }
    set_config(cmd, arg);
    return;
  }
  bool known = strcmp(cmd, "*IDN?") == 0 || strcmp(cmd, "VER?") == 0 ||
               strcmp(cmd, "PROTO?") == 0 || strcmp(cmd, "WIDTH?") == 0 ||
               strcmp(cmd, "PERIOD?") == 0 || strcmp(cmd, "COUNT?") == 0 ||
               strcmp(cmd, "DELAY?") == 0 || strcmp(cmd, "ARM") == 0 ||
               strcmp(cmd, "START") == 0 || strcmp(cmd, "STOP") == 0 ||
               strcmp(cmd, "STATUS?") == 0 || strcmp(cmd, "ERR?") == 0;
  if (!known) { reply_error(1, "unknown command"); return; }
  if (has_arg) { reply_error(2, "bad argument"); return; }

  if (strcmp(cmd, "*IDN?") == 0) {
    Serial.print("OK slgui-trigger," BOARD_NAME "," SERIAL_NO "," FW_VERSION "\n");
  } else if (strcmp(cmd, "VER?") == 0) {
    Serial.print("OK " FW_VERSION "\n");
  } else if (strcmp(cmd, "PROTO?") == 0) {
    reply_value(PROTO_VERSION);
  } else if (strcmp(cmd, "WIDTH?") == 0) {
    reply_value(g_width);
  } else if (strcmp(cmd, "PERIOD?") == 0) {
    reply_value(g_period);
  } else if (strcmp(cmd, "COUNT?") == 0) {
    reply_value(g_count);
  } else if (strcmp(cmd, "DELAY?") == 0) {
    reply_value(g_delay);
  } else if (strcmp(cmd, "ARM") == 0) {
    stop_train(ARMED);
    g_start_prev = digitalRead(PIN_START);
    reply_ok();
  } else if (strcmp(cmd, "START") == 0) {
    start_train();
    reply_ok();
  } else if (strcmp(cmd, "STOP") == 0) {
    stop_train(IDLE);
    reply_ok();
  } else if (strcmp(cmd, "STATUS?") == 0) {
    Serial.print("OK ");
    Serial.print(STATE_NAMES[g_state]);
    Serial.print(" "); Serial.print(g_sent);
    Serial.print(" "); Serial.print(g_count);
    Serial.print(" "); Serial.print(g_width);
    Serial.print(" "); Serial.print(g_period);
    Serial.print(" "); Serial.print(g_delay);
    Serial.print("\n");
  } else {  // ERR?
    int e = g_last_error;
    g_last_error = 0;
    reply_value((unsigned long)e);
  }
}

void poll_serial() {
  while (Serial.available() > 0) {
    int c = Serial.read();
    if (c < 0) return;
    if (c == '\n') {
      if (g_overflow) {
        reply_error(5, "line too long");
      } else {
        if (g_len > 0 && g_line[g_len - 1] == '\r') --g_len;
        g_line[g_len] = 0;
        handle_line(g_line);
      }
      g_len = 0;
      g_overflow = false;
    } else if (!g_overflow) {
      if (g_len >= LINE_MAX) {
        g_overflow = true;
      } else {
        g_line[g_len++] = (char)c;
      }
    }
  }
}

// one pass of the pulse scheduler: due edges in order camera rise, projector rise,
// camera fall, projector fall (unsigned differences survive micros() wrap-around)
void run_pulses() {
  if (g_state == ARMED) {
    int s = digitalRead(PIN_START);
    if (s == HIGH && g_start_prev == LOW) start_train();
    g_start_prev = s;
    return;
  }
  if (g_state != RUNNING) return;
  unsigned long now = micros();
  if (!g_cam_high && !g_proj_pending && !g_proj_high && (long)(now - g_next_rise) >= 0) {
    unsigned long scheduled = g_next_rise;
    digitalWrite(PIN_CAM, HIGH);
    g_rise_at = micros();          // widths and delay count from the real edge
    g_cam_high = true;
    if (g_delay == 0) {
      digitalWrite(PIN_PROJ, HIGH);
      g_proj_high = true;
    } else {
      g_proj_pending = true;
    }
    g_next_rise = scheduled + g_period;  // periods count from the schedule: no drift
    if ((long)(g_rise_at - g_next_rise) >= 0) g_next_rise = g_rise_at + g_period;  // no bursts
  }
  now = micros();
  if (g_proj_pending && (long)(now - (g_rise_at + g_delay)) >= 0) {
    digitalWrite(PIN_PROJ, HIGH);
    g_proj_pending = false;
    g_proj_high = true;
  }
  if (g_cam_high && (long)(now - (g_rise_at + g_width)) >= 0) {
    digitalWrite(PIN_CAM, LOW);
    g_cam_high = false;
  }
  if (g_proj_high && (long)(now - (g_rise_at + g_delay + g_width)) >= 0) {
    digitalWrite(PIN_PROJ, LOW);
    g_proj_high = false;
    ++g_sent;
    if (g_count != 0 && g_sent >= g_count) stop_train(DONE);
  }
}

void setup() {
  pinMode(PIN_CAM, OUTPUT);
  pinMode(PIN_PROJ, OUTPUT);
  pinMode(PIN_LED, OUTPUT);
  pinMode(PIN_START, INPUT);
  outputs_low();
  digitalWrite(PIN_LED, LOW);
  Serial.begin(115200);
}

void loop() {
  run_pulses();
  poll_serial();
}
