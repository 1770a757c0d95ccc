// RON colouring for CodeMirror: a stream tokenizer (comments, strings,
// numbers, struct and variant names, field names, booleans). RON has no
// grammar package on npm that is kept up; this is all the colouring an
// effect file needs.
import { StreamLanguage } from "@codemirror/language";

const ronMode = {
  name: "ron",
  startState: () => ({ comment: 0 }),
  token(stream, state) {
    if (state.comment > 0) {
      // Block comments nest in RON, as in Rust.
      while (!stream.eol()) {
        if (stream.match("/*")) state.comment++;
        else if (stream.match("*/")) {
          state.comment--;
          if (state.comment === 0) break;
        } else stream.next();
      }
      return "comment";
    }
    if (stream.eatSpace()) return null;
    if (stream.match("//")) {
      stream.skipToEnd();
      return "lineComment";
    }
    if (stream.match("/*")) {
      state.comment = 1;
      return "blockComment";
    }
    if (stream.peek() === '"') {
      stream.next();
      let escaped = false;
      while (!stream.eol()) {
        const c = stream.next();
        if (c === '"' && !escaped) return "string";
        escaped = !escaped && c === "\\";
      }
      return "string";
    }
    if (stream.match(/^-?(\d[\d_]*)(\.\d[\d_]*)?([eE][+-]?\d+)?/)) return "number";
    if (stream.match(/^(true|false)\b/)) return "bool";
    if (stream.match(/^[A-Z][A-Za-z0-9_]*/)) return "typeName";
    if (stream.match(/^[a-z_][A-Za-z0-9_]*(?=\s*:)/)) return "propertyName";
    if (stream.match(/^[a-z_][A-Za-z0-9_]*/)) return "variableName";
    if (stream.match(/^[()[\]{}]/)) return "bracket";
    stream.next();
    return "punctuation";
  },
  languageData: { commentTokens: { line: "//", block: { open: "/*", close: "*/" } } },
};

export const ron = StreamLanguage.define(ronMode);
