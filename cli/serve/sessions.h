/* facetoon serve: the in-memory session store. Each session holds one
 * opaque object (a face being edited) under a random 128-bit id. The store
 * has a size limit; adding to a full store evicts the least recently used
 * session that no request is using. A session is reference-counted: a
 * removed or evicted session is destroyed when its last request releases
 * it, and its `cancelled` flag tells running work (an export) to stop.
 * Thread-safe: one mutex guards the table; each session has its own lock
 * for its object (one pipeline is used by one thread at a time). */
#ifndef FT_SERVE_SESSIONS_H
#define FT_SERVE_SESSIONS_H

#include <stddef.h>

#define FT_SRV_ID_LEN 32 /* hex characters */

typedef struct ft_srv_store ft_srv_store;
typedef struct ft_srv_session ft_srv_session;

typedef void (*ft_srv_destroy_fn)(void *data);

/* NULL when out of memory. max_sessions >= 1. */
ft_srv_store *ft_srv_store_create(int max_sessions, ft_srv_destroy_fn destroy);
/* Destroys every session (no request may be running). NULL is a no-op. */
void ft_srv_store_destroy(ft_srv_store *st);

enum { FT_SRV_ADD_OK = 0, FT_SRV_ADD_BUSY = -1, FT_SRV_ADD_NOMEM = -2 };
/* Store data under a new id (id: FT_SRV_ID_LEN + 1 bytes). On a full store
 * the least recently used idle session is evicted (*evicted = 1); when
 * every session is in use, FT_SRV_ADD_BUSY and data stays the caller's.
 * held (may be NULL) receives the new session already acquired (release
 * it), so that nothing evicts it before the caller is done with it. */
int ft_srv_store_add(ft_srv_store *st, void *data, char *id, int *evicted,
                     ft_srv_session **held);
/* The session for id, held (and marked used now); NULL when unknown. */
ft_srv_session *ft_srv_store_acquire(ft_srv_store *st, const char *id);
void ft_srv_store_release(ft_srv_store *st, ft_srv_session *s);
/* Remove id: 0 done, -1 unknown. Running requests finish (or cancel). */
int ft_srv_store_remove(ft_srv_store *st, const char *id);
int ft_srv_store_count(ft_srv_store *st);

void *ft_srv_session_data(ft_srv_session *s);
/* Lock the session's object, waiting at most timeout_ms: 0 or -1 (timeout). */
int ft_srv_session_lock(ft_srv_session *s, int timeout_ms);
void ft_srv_session_unlock(ft_srv_session *s);
/* 1 once the session was removed or evicted. */
int ft_srv_session_cancelled(const ft_srv_session *s);

#endif
