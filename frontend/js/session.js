// Sign-in to a server that requires authentication (docs/security.md): the API token is kept in
// sessionStorage and sent as `Authorization: Bearer <token>` by api.js.
//
// Why sessionStorage and not localStorage: it lives only as long as the browser tab, is not shared
// with other tabs and is not written to disk for later sessions, so a token typed on a shared or
// borrowed machine is gone when the tab is closed, and a token stolen later from the profile's storage
// does not exist. (Any script of the page could read either; the dashboard loads no third-party
// script.) Not a cookie either: a bearer header is never sent by the browser on its own, so a page
// elsewhere cannot make authenticated requests (no CSRF).

const KEY = 'dmflab.token';

function store(storage) {
  if (storage) return storage;
  try { return globalThis.sessionStorage || null; } catch { return null; }
}

/** The token kept for this tab, or null. */
export function getToken(storage) {
  const s = store(storage);
  try { return (s && s.getItem(KEY)) || null; } catch { return null; }
}

export function setToken(token, storage) {
  const s = store(storage);
  const t = String(token || '').trim();
  if (s) s.setItem(KEY, t);
  return t;
}

export function clearToken(storage) {
  const s = store(storage);
  if (s) s.removeItem(KEY);
}

/** What a pasted value is: the token itself, also when pasted as "Bearer <token>" or with blanks. */
export function normaliseToken(text) {
  return String(text || '').trim().replace(/^bearer\s+/i, '').trim();
}

/**
 * Show the sign-in form in `section` (hiding the dashboard `shell`); on submit the token is checked
 * with GET /api/whoami (through `check(token)`, which resolves or rejects with an ApiError), kept,
 * and `onSignedIn()` runs (the dashboard reloads).
 */
export function mountSignIn(section, { check, onSignedIn, message = '' }) {
  const form = section.querySelector('.js-signin-form');
  const input = section.querySelector('.js-signin-token');
  const error = section.querySelector('.js-signin-error');
  section.hidden = false;
  if (message) { error.textContent = message; error.hidden = false; }
  input.focus();
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const token = normaliseToken(input.value);
    if (!token) return;
    error.hidden = true;
    try {
      await check(token);
    } catch (err) {
      error.textContent = err && err.status === 401 ? 'The server did not accept this token (unknown, revoked or mistyped).'
        : `Cannot sign in: ${(err && err.message) || err}`;
      error.hidden = false;
      input.select();
      return;
    }
    setToken(token);
    input.value = '';
    onSignedIn();
  });
}
