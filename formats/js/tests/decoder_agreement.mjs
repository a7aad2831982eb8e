// Shared by the folder tests that run each input through the JavaScript decoder and, when
// MEPACK_WASM_DECODER names a built mepack_decoder.wasm, through the WebAssembly decoder too.
import { readFileSync } from 'node:fs';
import { loadMepackWasm } from '../mepack_wasm.js';

const errorPrefix = 'error: ';

// The wasm module of MEPACK_WASM_DECODER, or null when the variable is unset.
export async function wasmFromEnvironment() {
  const path = process.env.MEPACK_WASM_DECODER;
  return path ? loadMepackWasm({ bytes: readFileSync(path) }) : null;
}

// decode()'s bytes, or "error: <message>" when it throws.
export function outcome(decode) {
  try {
    return decode();
  } catch (e) {
    return Buffer.from(errorPrefix + e.message);
  }
}

// As outcome(), for the wasm module: after an error it waits for the module to be usable again
// (a trap replaces the instance).
export async function wasmOutcome(wasm, decode) {
  try {
    return decode();
  } catch (e) {
    await wasm.ready();
    return Buffer.from(errorPrefix + e.message);
  }
}

// True (and a line on stderr) when the two outcomes differ: one decodes and the other refuses,
// both decode to different bytes, or the wasm trapped (a trap is a bug, not a refusal).
export function disagree(name, js, wasm) {
  const jsError = js.subarray(0, errorPrefix.length).toString() === errorPrefix;
  const wasmError = wasm.subarray(0, errorPrefix.length).toString() === errorPrefix;
  const trapped = wasmError && wasm.toString().includes('wasm decoder failed');
  if (!trapped && jsError === wasmError && (jsError || js.equals(wasm))) return false;
  const describe = (error, bytes, other) => (error ? bytes.toString() : other ? 'decodes' : 'decodes differently');
  console.error(`${name}: JS ${describe(jsError, js, true)} / wasm ${describe(wasmError, wasm, jsError)}`);
  return true;
}
