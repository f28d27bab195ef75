/*
 * The set of live instances of an FMU, so that freeing an instance twice (or freeing a
 * pointer that is no instance) is harmless: the FMI glue frees only what it finds here.
 * Calling fmiXFreeInstance twice is undefined in FMI; this costs one lock and a short list
 * walk per instantiation and free, nothing per step. Thread-safe.
 */
#ifndef LIVE_INSTANCES_H
#define LIVE_INSTANCES_H

/* Record p as live: 0, or -1 when out of memory. */
int live_add(const void *p);
/* Forget p: 1 if it was live, 0 if it was not (freed already, or never instantiated). */
int live_remove(const void *p);

#endif
