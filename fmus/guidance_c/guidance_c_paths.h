/* guidance_c_paths.h: the desired paths of the guidance and their text grammar, the C port of
 * fmus/guidance/auh_guidance_paths.py (grammar, equations and error messages there). */
#ifndef GUIDANCE_C_PATHS_H
#define GUIDANCE_C_PATHS_H

#include <stddef.h>

#include "fmu_model.h"

/* A waypoint takes at least the 6 characters "(0,0),", so a path text that fits in a String
 * value (fmu_model.h) has fewer waypoints than this. */
#define PATH_MAX_WAYPOINTS (FMU_STRING_CAPACITY / 6 + 1)
/* Every token is at least one character. */
#define PATH_MAX_TOKENS FMU_STRING_CAPACITY

typedef enum { PATH_CIRCLE, PATH_LINE, PATH_WAYPOINTS, PATH_LEMNISCATE } PathType;

/* A path's point, its first derivatives and the rate of its tangential angle at one w
 * (auh_guidance_paths.PathPoint). */
typedef struct {
    double x_k, y_k;     /* point [m] */
    double dx_k, dy_k;   /* x_k'(w), y_k'(w) [m per unit of w] */
    double dalpha_dw;    /* d(alpha)/dw [rad per unit of w] */
} PathPoint;

typedef struct {
    double x, y;
} PathVector;

typedef struct {
    PathType type;
    double cx, cy;            /* circle and lemniscate centre [m] */
    double radius, direction; /* circle: R [m], +1 ccw, -1 cw */
    double a;                 /* lemniscate half-width [m] */
    PathVector origin, unit;  /* line: (x0, y0) and the unit direction */
    int segment_count;        /* waypoints: points - 1 */
    PathVector points[PATH_MAX_WAYPOINTS];
    double starts[PATH_MAX_WAYPOINTS];          /* arc length at the start of segment i [m] */
    PathVector directions[PATH_MAX_WAYPOINTS];  /* unit direction of segment i */
} Path;

/* The parser's scratch memory (kept beside the path in the model's workspace). */
typedef enum { TOKEN_NUMBER, TOKEN_NAME, TOKEN_PUNCT } TokenKind;
typedef struct {
    TokenKind kind;
    size_t start, length;  /* in the text [bytes] */
} Token;
typedef enum { VALUE_NUMBER, VALUE_NAME, VALUE_POINT } ValueKind;
typedef struct {
    ValueKind kind;
    double x, y;           /* a number (x) or a point (x, y) */
    size_t token;          /* a name: its token */
} PathValue;
typedef struct {
    size_t name_token;
    PathValue value;
} PathKeyword;
typedef struct {
    Token tokens[PATH_MAX_TOKENS];
    PathValue positional[PATH_MAX_TOKENS];
    PathKeyword keywords[PATH_MAX_TOKENS];
} PathScratch;

/* Build the path described by `text`; 0, or 1 with "parameter path = '<text>': <reason>"
 * (the Python model's message) in `message`. */
int path_parse(const char *text, Path *path, PathScratch *scratch, char *message, size_t size);

/* Path point, first derivatives and dalpha/dw at path variable w. */
PathPoint path_evaluate(const Path *path, double w);

/* Python's repr() of a string of `length` bytes (single quotes unless it holds a ' and no ",
 * backslash escapes for quotes, backslashes and control characters). */
void path_repr_text(const char *text, size_t length, char *out, size_t size);

#endif /* GUIDANCE_C_PATHS_H */
