package org.logos.neo4j;

import java.util.HashMap;
import java.util.Map;

/** Command-line options with environment-variable fallbacks and defaults. */
final class Options {

    private static final String[][] KNOWN = {
        {"data-dir", "LOGOS_NEO4J_DATA", null},
        {"host", "LOGOS_NEO4J_HOST", "127.0.0.1"},
        {"port", "LOGOS_NEO4J_PORT", "7687"},
        {"auth", "LOGOS_NEO4J_AUTH", "on"},
        {"pagecache", "LOGOS_NEO4J_PAGECACHE", "128m"},
        {"tx-timeout", "LOGOS_NEO4J_TX_TIMEOUT", "120"},
        {"tx-memory", "LOGOS_NEO4J_TX_MEMORY", "128m"},
    };

    private Options() {}

    static Map<String, String> parse(String[] argv) {
        Map<String, String> given = new HashMap<>();
        for (int i = 0; i < argv.length; i++) {
            String arg = argv[i];
            if (!arg.startsWith("--") || i + 1 >= argv.length) {
                throw usage("unexpected argument: " + arg);
            }
            given.put(arg.substring(2), argv[++i]);
        }
        Map<String, String> out = new HashMap<>();
        for (String[] spec : KNOWN) {
            String value = given.remove(spec[0]);
            if (value == null) {
                value = System.getenv(spec[1]);
            }
            if (value == null) {
                value = spec[2];
            }
            if (value == null) {
                throw usage("--" + spec[0] + " (or " + spec[1] + ") is required");
            }
            out.put(spec[0], value);
        }
        if (!given.isEmpty()) {
            throw usage("unknown option: --" + given.keySet().iterator().next());
        }
        String auth = out.get("auth");
        if (!auth.equals("on") && !auth.equals("off")) {
            throw usage("--auth must be on or off, not " + auth);
        }
        return out;
    }

    private static IllegalArgumentException usage(String why) {
        return new IllegalArgumentException(why
                + "\nusage: launcher --data-dir DIR [--host 127.0.0.1] [--port 7687] [--auth on|off]"
                + " [--pagecache 128m] [--tx-timeout 120] [--tx-memory 128m]");
    }
}
