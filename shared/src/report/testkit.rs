//! Test helpers: a strict little XML well-formedness checker (the crate has no XML
//! dependency), element counting, PNG header reading and scratch directories.

use std::path::PathBuf;

/// One start (or empty-element) tag.
#[derive(Debug, Clone)]
pub struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
}

impl Element {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

fn check_entities(text: &str, at: usize) -> Result<(), String> {
    let mut rest = text;
    while let Some(i) = rest.find('&') {
        let tail = &rest[i + 1..];
        let end = tail
            .find(';')
            .ok_or_else(|| format!("unterminated entity near byte {at}"))?;
        let name = &tail[..end];
        let ok = matches!(name, "amp" | "lt" | "gt" | "quot" | "apos")
            || name
                .strip_prefix("#x")
                .is_some_and(|h| !h.is_empty() && h.chars().all(|c| c.is_ascii_hexdigit()))
            || name
                .strip_prefix('#')
                .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()));
        if !ok {
            return Err(format!("unknown entity &{name}; near byte {at}"));
        }
        rest = &tail[end + 1..];
    }
    Ok(())
}

/// Parses `text` as XML (declarations, comments, DOCTYPE, nested tags, quoted
/// attributes, entities) and returns its elements in document order, or what is wrong.
pub fn parse_xml(text: &str) -> Result<Vec<Element>, String> {
    let mut out = Vec::new();
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut i = 0;
    let b = text.as_bytes();
    while i < b.len() {
        if b[i] != b'<' {
            let end = text[i..].find('<').map_or(b.len(), |j| i + j);
            let chunk = &text[i..end];
            if stack.is_empty() && !chunk.trim().is_empty() {
                return Err(format!("text outside the root element at byte {i}"));
            }
            check_entities(chunk, i)?;
            i = end;
            continue;
        }
        let rest = &text[i..];
        if let Some(r) = rest.strip_prefix("<?") {
            i += 2 + r.find("?>").ok_or("unterminated <?")? + 2;
        } else if let Some(r) = rest.strip_prefix("<!--") {
            i += 4 + r.find("-->").ok_or("unterminated comment")? + 3;
        } else if rest.starts_with("<!") {
            i += rest.find('>').ok_or("unterminated <!")? + 1;
        } else if let Some(r) = rest.strip_prefix("</") {
            let end = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..end].trim();
            match stack.pop() {
                Some(open) if open == name => {}
                other => {
                    return Err(format!("end tag </{name}> at byte {i} closes {other:?}"));
                }
            }
            i += 2 + end + 1;
        } else {
            let r = &rest[1..];
            let name_end = r
                .find(|c: char| c.is_whitespace() || c == '/' || c == '>')
                .ok_or("unterminated start tag")?;
            let name = &r[..name_end];
            if name.is_empty() {
                return Err(format!("empty tag name at byte {i}"));
            }
            let mut j = name_end;
            let mut attrs = Vec::new();
            let self_closing = loop {
                let t = &r[j..];
                let trimmed = t.trim_start();
                j += t.len() - trimmed.len();
                if trimmed.starts_with("/>") {
                    j += 2;
                    break true;
                }
                if trimmed.starts_with('>') {
                    j += 1;
                    break false;
                }
                let eq = trimmed
                    .find('=')
                    .ok_or_else(|| format!("attribute without value in <{name}> at byte {i}"))?;
                let key = trimmed[..eq].trim();
                if key.is_empty() || key.contains(char::is_whitespace) {
                    return Err(format!("bad attribute name `{key}` in <{name}>"));
                }
                let after = trimmed[eq + 1..].trim_start();
                let quote = after
                    .chars()
                    .next()
                    .filter(|c| *c == '"' || *c == '\'')
                    .ok_or_else(|| format!("unquoted attribute `{key}` in <{name}>"))?;
                let close = after[1..]
                    .find(quote)
                    .ok_or_else(|| format!("unterminated attribute `{key}` in <{name}>"))?;
                let value = &after[1..1 + close];
                if value.contains('<') {
                    return Err(format!("`<` in attribute `{key}` of <{name}>"));
                }
                check_entities(value, i)?;
                if attrs.iter().any(|(k, _): &(String, String)| k == key) {
                    return Err(format!("duplicate attribute `{key}` in <{name}>"));
                }
                attrs.push((key.to_owned(), value.to_owned()));
                // Past the closing quote: offset of `after` in `trimmed`, opening quote,
                // value, closing quote.
                j += (trimmed.len() - after.len()) + 1 + close + 1;
            };
            if stack.is_empty() {
                roots += 1;
            }
            if !self_closing {
                stack.push(name.to_owned());
            }
            out.push(Element {
                name: name.to_owned(),
                attrs,
            });
            i += 1 + j;
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("element <{open}> is never closed"));
    }
    if roots != 1 {
        return Err(format!("{roots} root elements, XML needs exactly one"));
    }
    Ok(out)
}

pub fn count(elements: &[Element], name: &str) -> usize {
    elements.iter().filter(|e| e.name == name).count()
}

/// Polylines with more than two points: data series. Axes, ticks and legend samples
/// are two-point lines.
pub fn data_polylines(elements: &[Element]) -> usize {
    elements
        .iter()
        .filter(|e| e.name == "polyline")
        .filter(|e| {
            e.attr("points")
                .is_some_and(|p| p.split_whitespace().count() > 2)
        })
        .count()
}

/// Width and height from a PNG's signature and IHDR chunk.
pub fn png_dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if bytes.len() < 24 || bytes[..8] != SIGNATURE {
        return Err("no PNG signature".to_owned());
    }
    if &bytes[12..16] != b"IHDR" {
        return Err("first chunk is not IHDR".to_owned());
    }
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    Ok((be(16), be(20)))
}

/// A fresh, empty scratch directory for one test, removed when the guard drops.
pub fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
    crate::scratch::scratch_dir(&format!("report-{name}"))
}

#[test]
fn xml_checker_rejects_malformed_documents() {
    assert!(parse_xml("<svg a=\"1\"><g><polyline points=\"0,0 1,1 2,2\"/></g></svg>").is_ok());
    assert!(parse_xml("<svg><g></svg>").is_err(), "crossed tags");
    assert!(parse_xml("<svg a=1></svg>").is_err(), "unquoted attribute");
    assert!(parse_xml("<svg>a & b</svg>").is_err(), "bare ampersand");
    assert!(parse_xml("<svg></svg><svg></svg>").is_err(), "two roots");
    assert!(parse_xml("<svg>").is_err(), "unclosed");
    let e = parse_xml(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE html><html><p x='1' y=\"&lt;\">&amp;</p></html>",
    )
    .expect("valid");
    assert_eq!(e[1].attr("y"), Some("&lt;"));
    assert_eq!(
        data_polylines(&parse_xml("<s><polyline points=\"0,0 1,1\"/></s>").unwrap()),
        0
    );
}
