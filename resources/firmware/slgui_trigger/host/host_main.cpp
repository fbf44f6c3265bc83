// Host main() for slgui_trigger.ino: setup() once, then loop() until stdin closes.
#include "Arduino.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

extern void setup();
extern void loop();

HostSerial Serial;

static FILE *g_edges = 0;
static volatile sig_atomic_t g_start_edge = 0;
static unsigned char g_rx[4096];
static int g_rx_len = 0, g_rx_pos = 0;
static bool g_eof = false;
static int g_levels[64];

unsigned long micros() {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (unsigned long)ts.tv_sec * 1000000UL + (unsigned long)(ts.tv_nsec / 1000);
}

void pinMode(int, int) {}

void digitalWrite(int pin, int level) {
  if (pin < 0 || pin >= 64) return;
  if (g_levels[pin] == level) return;
  g_levels[pin] = level;
  if (g_edges) {
    fprintf(g_edges, "%lu %d %d\n", micros(), pin, level);
    fflush(g_edges);
  }
}

int digitalRead(int pin) {
  if (pin == 2 && g_start_edge) {
    g_start_edge = 0;
    return HIGH;
  }
  return LOW;
}

void HostSerial::begin(unsigned long) {
  int fl = fcntl(0, F_GETFL);
  fcntl(0, F_SETFL, fl | O_NONBLOCK);
}

int HostSerial::available() {
  if (g_rx_pos < g_rx_len) return g_rx_len - g_rx_pos;
  ssize_t n = ::read(0, g_rx, sizeof g_rx);
  if (n == 0) g_eof = true;
  if (n <= 0) return 0;
  g_rx_len = (int)n;
  g_rx_pos = 0;
  return g_rx_len;
}

int HostSerial::read() {
  if (!available()) return -1;
  return g_rx[g_rx_pos++];
}

static void out(const char *s, size_t n) {
  while (n > 0) {
    ssize_t w = ::write(1, s, n);
    if (w < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      exit(1);
    }
    s += w;
    n -= (size_t)w;
  }
}

void HostSerial::print(const char *s) { out(s, strlen(s)); }
void HostSerial::print(unsigned long v) { char b[24]; int n = snprintf(b, sizeof b, "%lu", v); out(b, (size_t)n); }
void HostSerial::print(long v) { char b[24]; int n = snprintf(b, sizeof b, "%ld", v); out(b, (size_t)n); }
void HostSerial::print(int v) { print((long)v); }
void HostSerial::print(unsigned int v) { print((unsigned long)v); }

static void on_usr1(int) { g_start_edge = 1; }

int main() {
  const char *path = getenv("SLGUI_TRIG_EDGES");
  if (path && *path) g_edges = fopen(path, "w");
  signal(SIGUSR1, on_usr1);
  setup();
  while (!g_eof) {
    loop();
    usleep(20);  // be kind to shared CI machines; adds tens of µs of edge jitter on the host
  }
  return 0;
}
