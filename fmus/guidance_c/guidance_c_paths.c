/* guidance_c_paths.c: the paths of the guidance and the parser of their text, ported from
 * fmus/guidance/auh_guidance_paths.py (the grammar, the equations and their sources are in
 * its docstrings and in fmus/guidance/README.md). The parser is a hand-written version of
 * the Python one: the same tokens (the regular expression _TOKEN), the same recursive
 * descent, the same checks in the same order and the same messages, so that a malformed
 * path is refused with the same words by both guidance FMUs. Text is handled as bytes: the
 * character positions in messages count UTF-8 characters, as Python counts str characters.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_instance.h"
#include "fmu_math.h"
#include "guidance_c_paths.h"

#define REASON_SIZE 1024
/* The token of a default NAME value (circle's dir = ccw): none in the text. */
#define NO_TOKEN ((size_t)-1)

static const char *const PATH_TYPES[] = {"circle", "line", "waypoints", "lemniscate"};
#define PATH_TYPE_COUNT 4

typedef struct {
    const char *text;
    PathScratch *scratch;
    size_t token_count, index;
    size_t positional_count, keyword_count;
    char reason[REASON_SIZE];
} Parser;

/* ------------------------------------------------------------------------------------------
 * Python's repr of the values in messages
 * ---------------------------------------------------------------------------------------- */
void path_repr_text(const char *text, size_t length, char *out, size_t size)
{
    size_t i, j = 0;
    char quote = '\'';
    if (memchr(text, '\'', length) && !memchr(text, '"', length))
        quote = '"';
    if (size < 8) {
        out[0] = '\0';
        return;
    }
    out[j++] = quote;
    for (i = 0; i < length && j + 6 < size; ++i) {
        unsigned char c = (unsigned char)text[i];
        if (c == (unsigned char)quote || c == '\\') {
            out[j++] = '\\';
            out[j++] = (char)c;
        } else if (c == '\t' || c == '\n' || c == '\r') {
            out[j++] = '\\';
            out[j++] = c == '\t' ? 't' : c == '\n' ? 'n' : 'r';
        } else if (c < 0x20 || c == 0x7f) {
            j += (size_t)snprintf(out + j, size - j, "\\x%02x", c);
        } else {
            out[j++] = (char)c;
        }
    }
    out[j++] = quote;
    out[j] = '\0';
}

/* A parsed value as Python writes it: 1.0, 'cw', (1.0, 2.0). */
static void repr_value(const Parser *p, const PathValue *value, char *out, size_t size)
{
    char x[40], y[40];
    const Token *token;
    switch (value->kind) {
    case VALUE_NUMBER:
        fmu_format_real(value->x, x);
        snprintf(out, size, "%s", x);
        break;
    case VALUE_POINT:
        fmu_format_real(value->x, x);
        fmu_format_real(value->y, y);
        snprintf(out, size, "(%s, %s)", x, y);
        break;
    default:
        if (value->token == NO_TOKEN) {
            snprintf(out, size, "'ccw'");
            break;
        }
        token = &p->scratch->tokens[value->token];
        path_repr_text(p->text + token->start, token->length, out, size);
    }
}

static void repr_token(const Parser *p, size_t index, char *out, size_t size)
{
    const Token *token = &p->scratch->tokens[index];
    path_repr_text(p->text + token->start, token->length, out, size);
}

static int fail_with(Parser *p, const char *format, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static int fail_with(Parser *p, const char *format, ...)
{
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(p->reason, sizeof p->reason, format, arguments);
    va_end(arguments);
    return 1;
}

/* ------------------------------------------------------------------------------------------
 * Tokens (auh_guidance_paths._TOKEN and _tokenize)
 * ---------------------------------------------------------------------------------------- */

/* Python's str.isspace() on ASCII, what \s and rstrip() match. */
static int is_space(char c)
{
    return c == ' ' || (c >= '\t' && c <= '\r') || (c >= 0x1c && c <= 0x1f);
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

static int is_name_start(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}

/* The length of a number at s ([+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?), 0 if none. */
static size_t number_length(const char *s)
{
    size_t i = 0, digits = 0;
    if (s[i] == '+' || s[i] == '-')
        ++i;
    while (is_digit(s[i]))
        ++i, ++digits;
    if (digits > 0) {
        if (s[i] == '.')
            ++i;
        while (is_digit(s[i]))
            ++i;
    } else {
        if (s[i] != '.' || !is_digit(s[i + 1]))
            return 0;
        ++i;
        while (is_digit(s[i]))
            ++i;
    }
    if (s[i] == 'e' || s[i] == 'E') {
        size_t j = i + 1;
        if (s[j] == '+' || s[j] == '-')
            ++j;
        if (is_digit(s[j])) {
            while (is_digit(s[j]))
                ++j;
            i = j;
        }
    }
    return i;
}

/* The characters (not bytes) of UTF-8 text before `offset`. */
static size_t character_position(const char *text, size_t offset)
{
    size_t i, characters = 0;
    for (i = 0; i < offset; ++i)
        characters += ((unsigned char)text[i] & 0xc0) != 0x80;
    return characters;
}

static int tokenize(Parser *p)
{
    const char *text = p->text;
    size_t end = strlen(text), position = 0;
    while (end > 0 && is_space(text[end - 1]))
        --end;
    while (position < end) {
        size_t start = position, length;
        Token *token = &p->scratch->tokens[p->token_count];
        while (is_space(text[start]))
            ++start;
        if ((length = number_length(text + start)) > 0) {
            token->kind = TOKEN_NUMBER;
        } else if (is_name_start(text[start])) {
            length = 1;
            while (is_name_start(text[start + length]) || is_digit(text[start + length]))
                ++length;
            token->kind = TOKEN_NAME;
        } else if (text[start] != '\0' && strchr("(),=", text[start])) {
            length = 1;
            token->kind = TOKEN_PUNCT;
        } else {
            char bad[40];
            size_t bad_length = 1;  /* one character: a UTF-8 lead byte and its followers */
            while (((unsigned char)text[start + bad_length] & 0xc0) == 0x80)
                ++bad_length;
            path_repr_text(text + start, bad_length, bad, sizeof bad);
            return fail_with(p, "unexpected character %s at position %lu", bad,
                             (unsigned long)(character_position(text, position) + 1));
        }
        token->start = start;
        token->length = length;
        ++p->token_count;
        position = start + length;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------
 * Recursive descent (auh_guidance_paths._Parser)
 * ---------------------------------------------------------------------------------------- */
static int at_end(const Parser *p) { return p->index >= p->token_count; }

static int token_is(const Parser *p, size_t index, TokenKind kind, const char *text)
{
    const Token *token;
    if (index >= p->token_count)
        return 0;
    token = &p->scratch->tokens[index];
    return token->kind == kind
           && (!text || (token->length == strlen(text)
                         && strncmp(p->text + token->start, text, token->length) == 0));
}

/* _next: the next token's index, or the "unexpected end" failure. */
static int next_token(Parser *p, const char *expected, size_t *index)
{
    if (at_end(p))
        return fail_with(p, "unexpected end of text (expected %s)", expected);
    *index = p->index++;
    return 0;
}

static int expect_punct(Parser *p, const char *symbol)
{
    char expected[8], found[REASON_SIZE / 2];
    size_t index = 0;
    snprintf(expected, sizeof expected, "'%s'", symbol);
    if (next_token(p, expected, &index))
        return 1;
    if (!token_is(p, index, TOKEN_PUNCT, symbol)) {
        repr_token(p, index, found, sizeof found);
        return fail_with(p, "expected %s, found %s", expected, found);
    }
    return 0;
}

static int parse_number(Parser *p, double *number)
{
    char found[REASON_SIZE / 2];
    size_t index = 0;
    const Token *token;
    if (next_token(p, "a number", &index))
        return 1;
    token = &p->scratch->tokens[index];
    if (token->kind != TOKEN_NUMBER) {
        repr_token(p, index, found, sizeof found);
        return fail_with(p, "expected a number, found %s", found);
    }
    *number = strtod(p->text + token->start, NULL);  /* correctly rounded, as float() */
    if (!isfinite(*number))
        return fail_with(p, "number %.*s is not finite", (int)token->length,
                         p->text + token->start);
    return 0;
}

static int parse_value(Parser *p, PathValue *value)
{
    char found[REASON_SIZE / 2];
    if (token_is(p, p->index, TOKEN_PUNCT, "(")) {
        ++p->index;
        value->kind = VALUE_POINT;
        return parse_number(p, &value->x) || expect_punct(p, ",")
               || parse_number(p, &value->y) || expect_punct(p, ")");
    }
    if (token_is(p, p->index, TOKEN_NUMBER, NULL)) {
        value->kind = VALUE_NUMBER;
        return parse_number(p, &value->x);
    }
    if (token_is(p, p->index, TOKEN_NAME, NULL)) {
        value->kind = VALUE_NAME;
        value->token = p->index++;
        return 0;
    }
    if (at_end(p))
        return fail_with(p, "unexpected end of text (expected a value)");
    repr_token(p, p->index, found, sizeof found);
    return fail_with(p, "expected a value, found %s", found);
}

static int same_token_text(const Parser *p, size_t a, size_t b)
{
    const Token *first = &p->scratch->tokens[a], *second = &p->scratch->tokens[b];
    return first->length == second->length
           && strncmp(p->text + first->start, p->text + second->start, first->length) == 0;
}

/* One argument: NAME "=" value (a keyword) or a value (positional). */
static int parse_argument(Parser *p)
{
    char name[REASON_SIZE / 2];
    size_t k;
    if (token_is(p, p->index, TOKEN_NAME, NULL) && token_is(p, p->index + 1, TOKEN_PUNCT, "=")) {
        PathKeyword *keyword = &p->scratch->keywords[p->keyword_count];
        keyword->name_token = p->index;
        p->index += 2;
        for (k = 0; k < p->keyword_count; ++k) {
            if (same_token_text(p, p->scratch->keywords[k].name_token, keyword->name_token)) {
                repr_token(p, keyword->name_token, name, sizeof name);
                return fail_with(p, "argument %s given twice", name);
            }
        }
        if (parse_value(p, &keyword->value))
            return 1;
        ++p->keyword_count;
        return 0;
    }
    if (p->keyword_count > 0)
        return fail_with(p, "positional argument after keyword argument");
    if (parse_value(p, &p->scratch->positional[p->positional_count]))
        return 1;
    ++p->positional_count;
    return 0;
}

/* The whole text: TYPE "(" [args] ")"; the type's index in PATH_TYPES. */
static int parse_text(Parser *p, int *type)
{
    char found[REASON_SIZE / 2];
    size_t index = 0;
    if (next_token(p, "a path type", &index))
        return 1;
    repr_token(p, index, found, sizeof found);
    if (!token_is(p, index, TOKEN_NAME, NULL))
        return fail_with(p, "expected a path type, found %s", found);
    for (*type = 0; *type < PATH_TYPE_COUNT; ++*type)
        if (token_is(p, index, TOKEN_NAME, PATH_TYPES[*type]))
            break;
    if (*type == PATH_TYPE_COUNT)
        return fail_with(p, "unknown path type %s (expected circle, line, waypoints, "
                         "lemniscate)", found);
    if (expect_punct(p, "("))
        return 1;
    if (!token_is(p, p->index, TOKEN_PUNCT, ")")) {
        for (;;) {
            if (parse_argument(p) || next_token(p, "',' or ')'", &index))
                return 1;
            if (token_is(p, index, TOKEN_PUNCT, ")"))
                break;
            if (!token_is(p, index, TOKEN_PUNCT, ",")) {
                repr_token(p, index, found, sizeof found);
                return fail_with(p, "expected ',' or ')', found %s", found);
            }
        }
    } else {
        ++p->index;
    }
    if (p->index != p->token_count) {
        repr_token(p, p->index, found, sizeof found);
        return fail_with(p, "unexpected text after ')': %s", found);
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------
 * Arguments of one path type (auh_guidance_paths._bind, _require_number, _build)
 * ---------------------------------------------------------------------------------------- */
#define MAX_NAMES 4

typedef struct {
    const char *type_name;
    int name_count;
    const char *names[MAX_NAMES];
    int has_default[MAX_NAMES];
    PathValue defaults[MAX_NAMES];
} Signature;

/* "cx, cy, R": the names of a signature for the messages. */
static void join_names(const Signature *s, char out[64])
{
    int n;
    out[0] = '\0';
    for (n = 0; n < s->name_count; ++n) {
        strcat(out, s->names[n]);
        if (n + 1 < s->name_count)
            strcat(out, ", ");
    }
}

static int bind(Parser *p, const Signature *s, PathValue values[MAX_NAMES])
{
    char name[REASON_SIZE / 2];
    int given[MAX_NAMES] = {0};
    size_t k;
    int n;
    if (p->positional_count > (size_t)s->name_count) {
        char joined[64];
        join_names(s, joined);
        return fail_with(p, "%s takes at most %d arguments (%s), got %lu", s->type_name,
                         s->name_count, joined, (unsigned long)p->positional_count);
    }
    for (k = 0; k < p->positional_count; ++k) {
        values[k] = p->scratch->positional[k];
        given[k] = 1;
    }
    for (k = 0; k < p->keyword_count; ++k) {
        const PathKeyword *keyword = &p->scratch->keywords[k];
        for (n = 0; n < s->name_count; ++n)
            if (token_is(p, keyword->name_token, TOKEN_NAME, s->names[n]))
                break;
        repr_token(p, keyword->name_token, name, sizeof name);
        if (n == s->name_count) {
            char joined[64];
            join_names(s, joined);
            return fail_with(p, "unknown argument %s for %s (expected %s)", name, s->type_name,
                             joined);
        }
        if (given[n])
            return fail_with(p, "argument %s given twice", name);
        values[n] = keyword->value;
        given[n] = 1;
    }
    for (n = 0; n < s->name_count; ++n) {
        if (given[n])
            continue;
        if (!s->has_default[n])
            return fail_with(p, "missing argument '%s' for %s", s->names[n], s->type_name);
        values[n] = s->defaults[n];
    }
    return 0;
}

static int require_numbers(Parser *p, const Signature *s, const PathValue values[], int count)
{
    char text[REASON_SIZE / 2];
    int n;
    for (n = 0; n < count; ++n) {
        if (values[n].kind != VALUE_NUMBER) {
            repr_value(p, &values[n], text, sizeof text);
            return fail_with(p, "%s argument %s = %s: must be a number", s->type_name,
                             s->names[n], text);
        }
    }
    return 0;
}

static PathValue number_value(double x)
{
    PathValue value;
    value.kind = VALUE_NUMBER;
    value.x = x;
    value.y = 0.0;
    value.token = NO_TOKEN;
    return value;
}

/* A NAME value equal to `name` (the default NAME is ccw). */
static int is_name(const Parser *p, const PathValue *value, const char *name)
{
    if (value->kind != VALUE_NAME)
        return 0;
    if (value->token == NO_TOKEN)
        return strcmp(name, "ccw") == 0;
    return token_is(p, value->token, TOKEN_NAME, name);
}

/* circle(cx=0, cy=0, R=10, dir=ccw): CirclePath. */
static int build_circle(Parser *p, Path *path)
{
    Signature s = {"circle", 4, {"cx", "cy", "R", "dir"}, {1, 1, 1, 1}, {{0}}};
    PathValue values[MAX_NAMES];
    char text[REASON_SIZE / 2];
    s.defaults[0] = number_value(0.0);
    s.defaults[1] = number_value(0.0);
    s.defaults[2] = number_value(10.0);
    s.defaults[3].kind = VALUE_NAME;
    s.defaults[3].token = NO_TOKEN;
    if (bind(p, &s, values) || require_numbers(p, &s, values, 3))
        return 1;
    if (values[2].x <= 0.0) {
        fmu_format_real(values[2].x, text);
        return fail_with(p, "circle radius R = %s: must be > 0", text);
    }
    if (!is_name(p, &values[3], "ccw") && !is_name(p, &values[3], "cw")) {
        repr_value(p, &values[3], text, sizeof text);
        return fail_with(p, "circle dir = %s: must be ccw or cw", text);
    }
    path->type = PATH_CIRCLE;
    path->cx = values[0].x;
    path->cy = values[1].x;
    path->radius = values[2].x;
    path->direction = is_name(p, &values[3], "ccw") ? 1.0 : -1.0;
    return 0;
}

/* line(x0, y0, x1, y1): LinePath, w the arc length from (x0, y0). */
static int build_line(Parser *p, Path *path)
{
    Signature s = {"line", 4, {"x0", "y0", "x1", "y1"}, {0, 0, 0, 0}, {{0}}};
    PathValue values[MAX_NAMES];
    char x[40], y[40];
    double length;
    if (bind(p, &s, values) || require_numbers(p, &s, values, 4))
        return 1;
    if (values[0].x == values[2].x && values[1].x == values[3].x) {
        fmu_format_real(values[0].x, x);
        fmu_format_real(values[1].x, y);
        return fail_with(p, "line points (x0, y0) = (x1, y1) = (%s, %s): must differ", x, y);
    }
    length = fmu_hypot(values[2].x - values[0].x, values[3].x - values[1].x);
    path->type = PATH_LINE;
    path->origin.x = values[0].x;
    path->origin.y = values[1].x;
    path->unit.x = (values[2].x - values[0].x) / length;
    path->unit.y = (values[3].x - values[1].x) / length;
    return 0;
}

/* waypoints((x0, y0), (x1, y1), ...): WaypointPath, w the arc length from the first. */
static int build_waypoints(Parser *p, Path *path)
{
    const PathValue *points = p->scratch->positional;
    char text[REASON_SIZE / 2];
    size_t count = p->positional_count, i;
    double arc_length = 0.0;
    if (p->keyword_count > 0) {
        repr_token(p, p->scratch->keywords[0].name_token, text, sizeof text);
        return fail_with(p, "waypoints takes only points, e.g. waypoints((0,0), (10,0)), not "
                         "keyword argument %s", text);
    }
    for (i = 0; i < count; ++i) {
        if (points[i].kind != VALUE_POINT) {
            repr_value(p, &points[i], text, sizeof text);
            return fail_with(p, "waypoint %lu = %s: must be a point (x, y)", (unsigned long)i,
                             text);
        }
    }
    if (count < 2)
        return fail_with(p, "waypoints needs at least two points, got %lu", (unsigned long)count);
    if (count > PATH_MAX_WAYPOINTS)  /* cannot happen within FMU_STRING_CAPACITY */
        return fail_with(p, "more than %d waypoints", PATH_MAX_WAYPOINTS);
    for (i = 1; i < count; ++i) {
        if (points[i].x == points[i - 1].x && points[i].y == points[i - 1].y) {
            repr_value(p, &points[i], text, sizeof text);
            return fail_with(p, "waypoints %lu and %lu are the same point %s",
                             (unsigned long)(i - 1), (unsigned long)i, text);
        }
    }
    path->type = PATH_WAYPOINTS;
    path->segment_count = (int)count - 1;
    for (i = 0; i < count; ++i) {
        path->points[i].x = points[i].x;
        path->points[i].y = points[i].y;
    }
    for (i = 0; i + 1 < count; ++i) {
        double dx = points[i + 1].x - points[i].x, dy = points[i + 1].y - points[i].y;
        double length = fmu_hypot(dx, dy);
        path->starts[i] = arc_length;
        path->directions[i].x = dx / length;
        path->directions[i].y = dy / length;
        arc_length += length;
    }
    return 0;
}

/* lemniscate(cx=0, cy=0, a=10): LemniscatePath (of Gerono). */
static int build_lemniscate(Parser *p, Path *path)
{
    Signature s = {"lemniscate", 3, {"cx", "cy", "a"}, {1, 1, 1}, {{0}}};
    PathValue values[MAX_NAMES];
    char text[40];
    s.defaults[0] = number_value(0.0);
    s.defaults[1] = number_value(0.0);
    s.defaults[2] = number_value(10.0);
    if (bind(p, &s, values) || require_numbers(p, &s, values, 3))
        return 1;
    if (values[2].x <= 0.0) {
        fmu_format_real(values[2].x, text);
        return fail_with(p, "lemniscate size a = %s: must be > 0", text);
    }
    path->type = PATH_LEMNISCATE;
    path->cx = values[0].x;
    path->cy = values[1].x;
    path->a = values[2].x;
    return 0;
}

int path_parse(const char *text, Path *path, PathScratch *scratch, char *message, size_t size)
{
    Parser parser;
    char quoted[REASON_SIZE];
    const char *c;
    int type = 0, failed = 0;
    memset(&parser, 0, sizeof parser);
    parser.text = text;
    parser.scratch = scratch;
    for (c = text; *c && is_space(*c); ++c)
        ;
    if (*c == '\0')
        failed = fail_with(&parser, "empty path description");
    else
        failed = tokenize(&parser) || parse_text(&parser, &type);
    if (!failed) {
        if (type == PATH_CIRCLE)
            failed = build_circle(&parser, path);
        else if (type == PATH_LINE)
            failed = build_line(&parser, path);
        else if (type == PATH_WAYPOINTS)
            failed = build_waypoints(&parser, path);
        else
            failed = build_lemniscate(&parser, path);
    }
    if (failed) {
        path_repr_text(text, strlen(text), quoted, sizeof quoted);
        snprintf(message, size, "parameter path = %s: %s", quoted, parser.reason);
    }
    return failed;
}

/* ------------------------------------------------------------------------------------------
 * Evaluation (the evaluate methods of auh_guidance_paths)
 * ---------------------------------------------------------------------------------------- */

/* bisect.bisect_right(starts, w) - 1, clamped to the segments (WaypointPath.segment_index):
 * segment i is used for s_i <= w < s_{i+1}, the first and last segments extended. */
static int segment_index(const Path *path, double w)
{
    int low = 0, high = path->segment_count;
    while (low < high) {
        int middle = (low + high) / 2;
        if (w < path->starts[middle])
            high = middle;
        else
            low = middle + 1;
    }
    if (low - 1 < 0)
        return 0;
    return low - 1 < path->segment_count - 1 ? low - 1 : path->segment_count - 1;
}

PathPoint path_evaluate(const Path *path, double w)
{
    PathPoint point;
    if (path->type == PATH_CIRCLE) {
        /* x_k = cx + R cos w, y_k = cy + dir R sin w; dalpha/dw = dir (paper eq. 32) */
        double radius_cos = path->radius * cos(w);
        double radius_sin = path->radius * sin(w);
        double sense = path->direction;
        point.x_k = path->cx + radius_cos;
        point.y_k = path->cy + sense * radius_sin;
        point.dx_k = -radius_sin;
        point.dy_k = sense * radius_cos;
        point.dalpha_dw = sense;
    } else if (path->type == PATH_LINE) {
        point.x_k = path->origin.x + w * path->unit.x;
        point.y_k = path->origin.y + w * path->unit.y;
        point.dx_k = path->unit.x;
        point.dy_k = path->unit.y;
        point.dalpha_dw = 0.0;
    } else if (path->type == PATH_WAYPOINTS) {
        int index = segment_index(path, w);
        double along = w - path->starts[index];
        point.x_k = path->points[index].x + along * path->directions[index].x;
        point.y_k = path->points[index].y + along * path->directions[index].y;
        point.dx_k = path->directions[index].x;
        point.dy_k = path->directions[index].y;
        point.dalpha_dw = 0.0;
    } else {
        /* Gerono: x_k = cx + a sin w, y_k = cy + a sin w cos w, x_k' = a cos w,
         * y_k' = a cos 2w, dalpha/dw = (sin w cos 2w - 2 cos w sin 2w)/(cos^2 w + cos^2 2w) */
        double sin_w = sin(w), cos_w = cos(w);
        double sin_2w = 2.0 * sin_w * cos_w, cos_2w = cos_w * cos_w - sin_w * sin_w;
        double a = path->a;
        point.dalpha_dw = (sin_w * cos_2w - 2.0 * cos_w * sin_2w)
                          / (cos_w * cos_w + cos_2w * cos_2w);
        point.x_k = path->cx + a * sin_w;
        point.y_k = path->cy + a * sin_w * cos_w;
        point.dx_k = a * cos_w;
        point.dy_k = a * cos_2w;
    }
    return point;
}
