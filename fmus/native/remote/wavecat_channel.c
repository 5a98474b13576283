/* wavecat native FMI 2.0 layer: the shared-memory channel between a host and its worker (wavecat_channel.h). */
#define _GNU_SOURCE
#include "wavecat_channel.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <linux/futex.h>
#include <poll.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#define HEADER 4096u
#define SEALS (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL)
#define DEFAULT_SPIN_US 50.0 /* docs/fmus.md: the round trip's figures */
#define QUICK_MAX 3             /* the saturating count of quick frames after an operation (wavecat_channel.h) */
#define QUICK_SPIN 2            /* spin from this count on */

/* The header's words (wavecat_channel.h). */
#define W_MAGIC 0
#define W_VERSION 4
#define W_CAPACITY 8
#define W_REQ_SEQ 64
#define W_REQ_LEN 68
#define W_HOST_CPU 72
#define W_WORKER_SLEEPS 128
#define W_REP_SEQ 192
#define W_REP_LEN 196
#define W_WORKER_CPU 200
#define W_HOST_SLEEPS 256

static uint32_t *word(const WcChannel *ch, size_t offset) { return (uint32_t *)(void *)(ch->base + offset); }

static long long now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* How long a receiver spins: $WAVECAT_WORKER_SPIN microseconds (default DEFAULT_SPIN_US; 0: never), and
   never on a single processor (the peer cannot run while this side spins). */
static long spin_ns(void) {
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) < 2) return 0;
    const char *t = getenv("WAVECAT_WORKER_SPIN");
    double us = t && *t ? strtod(t, NULL) : DEFAULT_SPIN_US;
    if (!(us > 0.0)) return 0;
    return us > 1e6 ? 1000000000L : (long)(us * 1000.0);
}

static void setup(WcChannel *ch, unsigned char *base, size_t size, int worker) {
    ch->base = base;
    ch->size = size;
    ch->capacity = (size - HEADER) / 2;
    ch->worker = worker;
    ch->sent = ch->received = 0;
    ch->spin_ns = spin_ns();
    memset(ch->quick, QUICK_MAX, sizeof ch->quick);
}

/* Where this side runs (the peer spins only while it runs on another processor). */
static void say_cpu(WcChannel *ch) {
    __atomic_store_n(word(ch, ch->worker ? W_WORKER_CPU : W_HOST_CPU), (uint32_t)sched_getcpu(), __ATOMIC_RELAXED);
}

int wc_channel_create(WcChannel *ch, int *fd, char *error, size_t error_size) {
    size_t size = HEADER + 2 * (size_t)WC_CHANNEL_CAPACITY;
    *fd = memfd_create("wavecat-channel", MFD_CLOEXEC | MFD_ALLOW_SEALING);
    if (*fd < 0) {
        snprintf(error, error_size, "no memory file for the channel: %s", strerror(errno));
        return -1;
    }
    if (ftruncate(*fd, (off_t)size) != 0 || fcntl(*fd, F_ADD_SEALS, SEALS) != 0) {
        snprintf(error, error_size, "the channel's memory file cannot be sized and sealed: %s", strerror(errno));
        close(*fd);
        *fd = -1;
        return -1;
    }
    void *base = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED, *fd, 0);
    if (base == MAP_FAILED) {
        snprintf(error, error_size, "the channel cannot be mapped: %s", strerror(errno));
        close(*fd);
        *fd = -1;
        return -1;
    }
    setup(ch, (unsigned char *)base, size, 0);
    *word(ch, W_MAGIC) = WC_CHANNEL_MAGIC;
    *word(ch, W_VERSION) = WC_CHANNEL_VERSION;
    *word(ch, W_CAPACITY) = WC_CHANNEL_CAPACITY;
    say_cpu(ch);
    return 0;
}

int wc_channel_attach(WcChannel *ch, int fd) {
    struct stat st;
    size_t size = HEADER + 2 * (size_t)WC_CHANNEL_CAPACITY;
    if (fstat(fd, &st) != 0 || (size_t)st.st_size != size) return -1;
    int seals = fcntl(fd, F_GET_SEALS);
    if (seals < 0 || (seals & SEALS) != SEALS) return -1;
    void *base = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    if (base == MAP_FAILED) return -1;
    setup(ch, (unsigned char *)base, size, 1);
    if (*word(ch, W_MAGIC) != WC_CHANNEL_MAGIC || *word(ch, W_VERSION) != WC_CHANNEL_VERSION ||
        *word(ch, W_CAPACITY) != WC_CHANNEL_CAPACITY) {
        wc_channel_close(ch);
        return -1;
    }
    return 0;
}

int wc_channel_keep_apart(WcChannel *ch) {
    const char *pin = getenv("WAVECAT_WORKER_PIN");
    if ((pin && strcmp(pin, "0") == 0) || !ch->base) return -1;
    cpu_set_t set;
    uint32_t host = __atomic_load_n(word(ch, W_HOST_CPU), __ATOMIC_RELAXED);
    if (host >= CPU_SETSIZE || sched_getaffinity(0, sizeof set, &set) != 0 || CPU_COUNT(&set) < 2 ||
        !CPU_ISSET(host, &set))
        return -1;
    CPU_CLR(host, &set);
    return sched_setaffinity(0, sizeof set, &set) == 0 ? (int)host : -1;
}

void wc_channel_close(WcChannel *ch) {
    if (ch->base) munmap(ch->base, ch->size);
    ch->base = NULL;
}

static void futex_wake(uint32_t *w) { syscall(SYS_futex, w, FUTEX_WAKE, 1, NULL, NULL, 0); }

static void futex_wait(uint32_t *w, uint32_t value, long long ns) {
    struct timespec ts = {(time_t)(ns / 1000000000LL), (long)(ns % 1000000000LL)};
    syscall(SYS_futex, w, FUTEX_WAIT, value, &ts, NULL, 0);
}

/* The peer closed its socket (it ended, or freed the instance). */
static int peer_gone(int fd) {
    struct pollfd p = {fd, POLLRDHUP, 0};
    return poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR | POLLNVAL));
}

int wc_link_send(WcLink *link, const WcBuf *b) {
    WcChannel *ch = link->channel;
    if (!ch) return wc_send(link->fd, b);
    if (b->failed) return -1;
    say_cpu(ch);
    int on_socket = b->len > ch->capacity;
    if (!on_socket) memcpy(ch->base + HEADER + (ch->worker ? ch->capacity : 0), b->data, b->len);
    __atomic_store_n(word(ch, ch->worker ? W_REP_LEN : W_REQ_LEN), on_socket ? WC_CHANNEL_ON_SOCKET : (uint32_t)b->len,
                     __ATOMIC_RELAXED);
    __atomic_store_n(word(ch, ch->worker ? W_REP_SEQ : W_REQ_SEQ), ++ch->sent, __ATOMIC_SEQ_CST);
    if (__atomic_load_n(word(ch, ch->worker ? W_HOST_SLEEPS : W_WORKER_SLEEPS), __ATOMIC_SEQ_CST))
        futex_wake(word(ch, ch->worker ? W_REP_SEQ : W_REQ_SEQ));
    /* a long frame after its announcement: the receiver reads the socket only once it has seen it */
    return on_socket ? wc_send(link->fd, b) : 0;
}

int wc_link_recv(WcLink *link, WcBuf *b, int timeout_ms, size_t max, unsigned after) {
    WcChannel *ch = link->channel;
    if (!ch) return wc_recv_max(link->fd, b, timeout_ms, max);
    long long start = now_ns(), deadline = timeout_ms < 0 ? -1 : start + (long long)timeout_ms * 1000000LL;
    uint32_t *seq = word(ch, ch->worker ? W_REQ_SEQ : W_REP_SEQ);
    uint32_t *sleeps = word(ch, ch->worker ? W_WORKER_SLEEPS : W_HOST_SLEEPS);
    uint32_t want = ch->received + 1;
    unsigned char *quick = &ch->quick[after % sizeof ch->quick];
    long spin = *quick >= QUICK_SPIN ? ch->spin_ns : 0; /* spin only where the frame came quickly lately */
    const uint32_t *peer_cpu = word(ch, ch->worker ? W_HOST_CPU : W_WORKER_CPU);
    for (unsigned spins = 0; __atomic_load_n(seq, __ATOMIC_ACQUIRE) != want; ++spins) {
        /* never on the peer's processor: there this side's spinning only keeps the peer from running */
        if ((spins & 63u) == 0 && (now_ns() - start >= spin ||
                                   (uint32_t)sched_getcpu() == __atomic_load_n(peer_cpu, __ATOMIC_RELAXED)))
            break;
        __builtin_ia32_pause();
    }
    while (__atomic_load_n(seq, __ATOMIC_ACQUIRE) != want) {
        long long slice = ch->worker ? 100000000LL : 10000000LL; /* between looks at the socket */
        if (deadline >= 0) {
            long long left = deadline - now_ns();
            if (left <= 0) return -2;
            if (left < slice) slice = left;
        }
        __atomic_store_n(sleeps, 1u, __ATOMIC_SEQ_CST);
        uint32_t seen = __atomic_load_n(seq, __ATOMIC_SEQ_CST);
        if (seen != want) futex_wait(seq, seen, slice);
        __atomic_store_n(sleeps, 0u, __ATOMIC_RELAXED);
        if (__atomic_load_n(seq, __ATOMIC_ACQUIRE) != want && peer_gone(link->fd)) return -1;
    }
    ch->received = want;
    say_cpu(ch);
    if (now_ns() - start < ch->spin_ns) *quick += *quick < QUICK_MAX;
    else *quick -= *quick > 0;
    uint32_t n = __atomic_load_n(word(ch, ch->worker ? W_REQ_LEN : W_REP_LEN), __ATOMIC_RELAXED);
    if (n == WC_CHANNEL_ON_SOCKET) {
        int left = -1;
        if (deadline >= 0) {
            long long ms = (deadline - now_ns()) / 1000000LL;
            left = ms < 1 ? 1 : ms > INT_MAX ? INT_MAX : (int)ms;
        }
        return wc_recv_max(link->fd, b, left, max);
    }
    if (n > ch->capacity || n > max) return -3;
    wc_buf_reset(b);
    wc_put(b, ch->base + HEADER + (ch->worker ? 0 : ch->capacity), n); /* a copy: the peer cannot change it now */
    return b->failed ? -1 : 0;
}
