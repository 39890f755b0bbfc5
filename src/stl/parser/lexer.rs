//! The tokenizer: formula text → tokens with their spans.

use super::{ParseError, ParseErrorKind};
use crate::diag::Span;

/// A token of the formula syntax.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
    Num(String),
    Ident(String),
    LParen,
    RParen,
    LBrack,
    RBrack,
    Comma,
    Colon,
    Plus,
    Minus,
    Star,
    Slash,
    Ge,
    Gt,
    Le,
    Lt,
    Not,
    And,
    Or,
    Implies,
    Iff,
    BoxOp,
    DiamondOp,
    Eof,
}

/// A token as an error message names it.
pub(super) fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Ident(i) => format!("`{i}`"),
        Tok::Eof => "end of formula".to_string(),
        other => format!("`{}`", symbol(other)),
    }
}

fn symbol(t: &Tok) -> &'static str {
    match t {
        Tok::LParen => "(",
        Tok::RParen => ")",
        Tok::LBrack => "[",
        Tok::RBrack => "]",
        Tok::Comma => ",",
        Tok::Colon => ":",
        Tok::Plus => "+",
        Tok::Minus => "-",
        Tok::Star => "*",
        Tok::Slash => "/",
        Tok::Ge => ">=",
        Tok::Gt => ">",
        Tok::Le => "<=",
        Tok::Lt => "<",
        Tok::Not => "!",
        Tok::And => "&",
        Tok::Or => "|",
        Tok::Implies => "->",
        Tok::Iff => "<->",
        Tok::BoxOp => "[]_",
        Tok::DiamondOp => "<>_",
        _ => "?",
    }
}

/// The tokens of `text`, ending with [`Tok::Eof`].
pub(super) fn tokenize(text: &str) -> Result<Vec<(Tok, Span)>, ParseError> {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let rest = &text[i..];
        let two = |s: &str| rest.starts_with(s);
        let (tok, len) = if two("<->") {
            (Tok::Iff, 3)
        } else if two("<>_") {
            (Tok::DiamondOp, 3)
        } else if two("<>") {
            (Tok::DiamondOp, 2)
        } else if two("[]_") {
            (Tok::BoxOp, 3)
        } else if two("[]") {
            (Tok::BoxOp, 2)
        } else if two("->") || two("=>") {
            (Tok::Implies, 2)
        } else if two(">=") {
            (Tok::Ge, 2)
        } else if two("<=") {
            (Tok::Le, 2)
        } else if two("&&") {
            (Tok::And, 2)
        } else if two("||") {
            (Tok::Or, 2)
        } else if c.is_ascii_digit()
            || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit() || bytes[j] == b'.' || bytes[j] == b'_')
            {
                j += 1;
            }
            if j < bytes.len() && (bytes[j] == b'e' || bytes[j] == b'E') {
                let mut k = j + 1;
                if k < bytes.len() && (bytes[k] == b'+' || bytes[k] == b'-') {
                    k += 1;
                }
                if k < bytes.len() && bytes[k].is_ascii_digit() {
                    while k < bytes.len() && bytes[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            (Tok::Num(text[i..j].to_string()), j - i)
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                j += 1;
            }
            (Tok::Ident(text[i..j].to_string()), j - i)
        } else {
            let t = match c {
                b'(' => Tok::LParen,
                b')' => Tok::RParen,
                b'[' => Tok::LBrack,
                b']' => Tok::RBrack,
                b',' => Tok::Comma,
                b':' => Tok::Colon,
                b'+' => Tok::Plus,
                b'-' => Tok::Minus,
                b'*' => Tok::Star,
                b'/' => Tok::Slash,
                b'>' => Tok::Gt,
                b'<' => Tok::Lt,
                b'!' | b'~' => Tok::Not,
                b'&' => Tok::And,
                b'|' => Tok::Or,
                _ => {
                    let ch = rest.chars().next().unwrap_or('?');
                    return Err(ParseError {
                        kind: ParseErrorKind::BadChar(ch),
                        span: Span::new(i, i + ch.len_utf8()),
                    });
                }
            };
            (t, 1)
        };
        i += len;
        out.push((tok, Span::new(start, i)));
    }
    out.push((Tok::Eof, Span::new(text.len(), text.len())));
    Ok(out)
}
