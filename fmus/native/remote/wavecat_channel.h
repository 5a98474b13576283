/*
 * wavecat native FMI 2.0 layer: the fast wire between a host and its worker process, a shared-memory
 * channel beside the socket (wavecat_channel.c).
 *
 * The host makes a sealed memory file (its size can never change, so no mapping of it can fault) and
 * hands it to the worker as fd 4; a worker that maps it says so in its hello, and from then on every
 * frame of at most the channel's capacity crosses in the shared memory: the sender copies it into its
 * area, publishes its length and a sequence number, and wakes the receiver only if the receiver has
 * gone to sleep (a futex). The receiver waits by spinning a short while (the other side is usually
 * done within microseconds, where it was lately; never while both run on one processor) and then sleeps on the futex in slices, looking at the socket between them
 * (a closed socket: the peer is gone). A longer frame is announced in the channel and sent on the
 * socket. The receiver copies a frame out of the shared memory before it reads it: what the peer
 * writes afterwards cannot change a frame being checked. Without a channel (a worker that does not map
 * it) the frames go on the socket, as before.
 *
 * Layout of the memory file (native byte order, offsets in bytes):
 *   0    magic "WCCH" (0x48434357), 4 version, 8 capacity of each area
 *   64   request sequence, 68 request length (the host's side; WC_CHANNEL_ON_SOCKET: on the socket), 72 the
 *        processor the host last ran on
 *   128  the worker sleeps (1) on the request sequence
 *   192  reply sequence, 196 reply length (the worker's side), 200 the processor the worker last ran on
 *   256  the host sleeps (1) on the reply sequence
 *   4096 the request area, then the reply area (capacity bytes each)
 * Each side counts the frames it sent and received; frame k carries sequence k.
 */
#ifndef WAVECAT_CHANNEL_H
#define WAVECAT_CHANNEL_H

#include <stddef.h>
#include <stdint.h>

#include "wavecat_wire.h"

#define WC_CHANNEL_MAGIC 0x48434357u
#define WC_CHANNEL_VERSION 1u
#define WC_CHANNEL_FD 4                  /* the worker's fd of the memory file */
#define WC_CHANNEL_CAPACITY (1u << 20)   /* bytes of a frame in the channel at most; longer ones go on the socket */
#define WC_CHANNEL_ON_SOCKET 0xFFFFFFFFu /* a frame's length: the frame follows on the socket */

typedef struct {
    unsigned char *base;
    size_t size, capacity;
    int worker; /* this side is the worker (sends replies, receives requests) */
    uint32_t sent, received;
    long spin_ns;              /* how long a receiver spins before it sleeps */
    unsigned char quick[64];   /* per operation before the wait: did the frame come within spin_ns lately */
} WcChannel;

/* A frame's way: the socket, and the channel when there is one. */
typedef struct {
    int fd;
    WcChannel *channel; /* NULL: the socket alone */
} WcLink;

/* The host: a new sealed memory file of the channel's size, mapped. Its descriptor (close-on-exec) in
   *fd: 0, or -1 with the reason in `error`. */
int wc_channel_create(WcChannel *ch, int *fd, char *error, size_t error_size);
/* The worker: map the host's memory file (fd), after checking its seals, size and header: 0, or -1. */
int wc_channel_attach(WcChannel *ch, int fd);
/* The worker: keep off the processor the host ran on when it made the channel (of the processors this process
   may use, when there are two or more; not with $WAVECAT_WORKER_PIN=0). The two then spin on two processors,
   not one keeping the other from running: a round trip of a microsecond or two where it would be the twenty
   of a wake-up (docs/fmus.md). The processor kept off, or -1 (nothing changed). */
int wc_channel_keep_apart(WcChannel *ch);
void wc_channel_close(WcChannel *ch);

/* Send a frame: 0, or -1 (the peer is gone). */
int wc_link_send(WcLink *link, const WcBuf *b);
/* Receive a frame of at most `max` bytes within timeout_ms (< 0: no limit), as wc_recv_max: 0, -1 (the
   peer is gone, or a malformed frame), -2 (timeout), -3 (longer than `max`, or than the channel can hold).
   `after` is the operation this wait follows (the host: the request's; the worker: the last reply's): the
   receiver spins only after operations whose next frame came within the spin time lately (a saturating
   count per operation), so a worker whose host is busy elsewhere sleeps at once instead of taking a
   processor from the worker that is computing. */
int wc_link_recv(WcLink *link, WcBuf *b, int timeout_ms, size_t max, unsigned after);

#endif
