/* The set of live instances (live_instances.h): a list under a lock that needs no initialisation. */
#include <stdlib.h>

#include "live_instances.h"

#ifdef _WIN32
#include <windows.h>
static SRWLOCK lock = SRWLOCK_INIT;
#define LOCK() AcquireSRWLockExclusive(&lock)
#define UNLOCK() ReleaseSRWLockExclusive(&lock)
#else
#include <pthread.h>
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
#define LOCK() pthread_mutex_lock(&lock)
#define UNLOCK() pthread_mutex_unlock(&lock)
#endif

typedef struct Node {
    const void *p;
    struct Node *next;
} Node;

static Node *live = NULL;

int live_add(const void *p)
{
    Node *node = malloc(sizeof(Node));
    if (node == NULL) return -1;
    node->p = p;
    LOCK();
    node->next = live;
    live = node;
    UNLOCK();
    return 0;
}

int live_remove(const void *p)
{
    Node **at, *found = NULL;
    LOCK();
    for (at = &live; *at != NULL; at = &(*at)->next)
        if ((*at)->p == p) {
            found = *at;
            *at = found->next;
            break;
        }
    UNLOCK();
    free(found);
    return found != NULL;
}
