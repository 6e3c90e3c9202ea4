package org.logos.neo4j;

import java.io.IOException;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.nio.file.StandardCopyOption;
import java.nio.file.attribute.PosixFilePermissions;
import java.security.SecureRandom;
import java.time.Duration;
import java.util.Base64;
import java.util.List;
import java.util.Map;
import java.util.concurrent.CountDownLatch;

import inet.ipaddr.IPAddressString;
import org.neo4j.configuration.GraphDatabaseInternalSettings;
import org.neo4j.configuration.GraphDatabaseSettings;
import org.neo4j.configuration.connectors.BoltConnector;
import org.neo4j.configuration.connectors.HttpConnector;
import org.neo4j.configuration.helpers.SocketAddress;
import org.neo4j.dbms.api.DatabaseManagementService;
import org.neo4j.dbms.api.DatabaseManagementServiceBuilder;
import org.neo4j.graphdb.GraphDatabaseService;
import org.neo4j.graphdb.TransactionTerminatedException;

/**
 * Runs the Neo4j Community engine embedded with the Bolt connector.
 *
 * <p>Options (each also read from an environment variable):
 * --data-dir (LOGOS_NEO4J_DATA, required), --host (LOGOS_NEO4J_HOST, default 127.0.0.1),
 * --port (LOGOS_NEO4J_PORT, default 7687), --auth on|off (LOGOS_NEO4J_AUTH, default on),
 * --pagecache (LOGOS_NEO4J_PAGECACHE, default 128m), --tx-timeout seconds (LOGOS_NEO4J_TX_TIMEOUT,
 * default 120), --tx-memory (LOGOS_NEO4J_TX_MEMORY, default 128m). Heap is set with the JVM's -Xmx.
 *
 * <p>Locked down: LOAD CSV may read no file (file URLs off, import root an empty folder) and fetch no
 * URL (every IPv4 and IPv6 address is blocked for Cypher); every transaction ends after the timeout
 * and may use at most the transaction memory.
 *
 * <p>With auth on, the password of user "neo4j" is generated on first start and kept in
 * DATA/auth/password (mode 600). Readiness: DATA/ready is written (with the Bolt URI) once the
 * default database is available and removed on shutdown. SIGTERM shuts the engine down cleanly.
 */
public final class Launcher {

    private Launcher() {}

    /** An empty folder, owner-only, as the import root: even a file URL that got through finds nothing. */
    private static Path emptyImportRoot(Path dataDir) throws IOException {
        Path root = dataDir.resolve("import-empty");
        Files.createDirectories(root);
        Files.setPosixFilePermissions(root, PosixFilePermissions.fromString("rwx------"));
        return root;
    }

    public static void main(String[] argv) {
        try {
            run(argv);
        } catch (Exception e) {
            e.printStackTrace();
            System.exit(1);
        }
    }

    private static void run(String[] argv) throws Exception {
        Map<String, String> opts = Options.parse(argv);
        Path dataDir = Path.of(opts.get("data-dir")).toAbsolutePath();
        String host = opts.get("host");
        int port = Integer.parseInt(opts.get("port"));
        boolean auth = !"off".equals(opts.get("auth"));
        Files.createDirectories(dataDir);
        Path ready = dataDir.resolve("ready");
        Files.deleteIfExists(ready);

        DatabaseManagementService dbms = new DatabaseManagementServiceBuilder(dataDir)
                .setConfig(BoltConnector.enabled, true)
                .setConfig(BoltConnector.listen_address, new SocketAddress(host, port))
                .setConfig(BoltConnector.advertised_address, new SocketAddress(host, port))
                .setConfig(HttpConnector.enabled, false)
                .setConfig(GraphDatabaseSettings.auth_enabled, auth)
                // no lock-out after failed logins: another local process failing on purpose would lock
                // the store out; the generated password is 192 random bits, so guessing is hopeless anyway
                .setConfig(GraphDatabaseSettings.auth_max_failed_attempts, 0)
                .setConfig(GraphDatabaseSettings.pagecache_memory, parseBytes(opts.get("pagecache")))
                .setConfig(GraphDatabaseSettings.allow_file_urls, false)
                .setConfig(GraphDatabaseSettings.load_csv_file_url_root, emptyImportRoot(dataDir))
                .setConfig(GraphDatabaseInternalSettings.cypher_ip_blocklist,
                        List.of(new IPAddressString("0.0.0.0/0"), new IPAddressString("::/0")))
                .setConfig(GraphDatabaseSettings.transaction_timeout,
                        Duration.ofSeconds(Long.parseLong(opts.get("tx-timeout"))))
                .setConfig(GraphDatabaseSettings.memory_transaction_max_size, parseBytes(opts.get("tx-memory")))
                .build();

        CountDownLatch stopped = new CountDownLatch(1);
        Runtime.getRuntime().addShutdownHook(new Thread(() -> {
            try {
                Files.deleteIfExists(ready);
            } catch (IOException ignored) {
                // the marker is advisory; shutting the engine down matters more
            }
            dbms.shutdown();
            System.out.println("neo4j stopped");
            System.out.flush();
            stopped.countDown();
        }, "neo4j-shutdown"));

        GraphDatabaseService db = dbms.database(GraphDatabaseSettings.DEFAULT_DATABASE_NAME);
        while (!db.isAvailable(1000)) {
            System.out.println("waiting for the default database");
        }
        if (auth) {
            ensurePassword(dbms, dataDir);
        }
        String uri = "bolt://" + host + ":" + port;
        Path tmp = dataDir.resolve("ready.tmp");
        Files.writeString(tmp, uri + "\n", StandardCharsets.UTF_8);
        Files.move(tmp, ready, StandardCopyOption.ATOMIC_MOVE);
        System.out.println("neo4j ready " + uri + " auth=" + (auth ? "on" : "off"));
        System.out.flush();
        stopped.await();
    }

    /** Sets a generated password for user neo4j on first start; later starts reuse the kept one. */
    private static void ensurePassword(DatabaseManagementService dbms, Path dataDir) throws IOException {
        Path dir = dataDir.resolve("auth");
        Path file = dir.resolve("password");
        if (Files.exists(file)) {
            return;
        }
        Files.createDirectories(dir);
        byte[] raw = new byte[24];
        new SecureRandom().nextBytes(raw);
        String password = Base64.getUrlEncoder().withoutPadding().encodeToString(raw);
        GraphDatabaseService system = dbms.database(GraphDatabaseSettings.SYSTEM_DATABASE_NAME);
        for (int attempt = 1; ; attempt++) {
            // on a busy machine the system database can still be settling just after start
            try {
                while (!system.isAvailable(1000)) {
                    System.out.println("waiting for the system database");
                }
                system.executeTransactionally("ALTER USER neo4j SET PASSWORD $password CHANGE NOT REQUIRED",
                        Map.of("password", password));
                break;
            } catch (TransactionTerminatedException e) {
                if (attempt == 10) {
                    throw e;
                }
                System.out.println("setting the password failed (" + e.getMessage() + "); trying again");
                sleep(1000);
            }
        }
        Path tmp = dir.resolve("password.tmp");
        Files.writeString(tmp, password, StandardCharsets.UTF_8);
        Files.setPosixFilePermissions(tmp, PosixFilePermissions.fromString("rw-------"));
        Files.move(tmp, file, StandardCopyOption.ATOMIC_MOVE);
    }

    private static void sleep(long millis) {
        try {
            Thread.sleep(millis);
        } catch (InterruptedException e) {
            Thread.currentThread().interrupt();
        }
    }

    private static long parseBytes(String text) {
        String t = text.trim().toLowerCase();
        long unit = 1;
        char last = t.charAt(t.length() - 1);
        if (last == 'k' || last == 'm' || last == 'g') {
            unit = last == 'k' ? 1L << 10 : last == 'm' ? 1L << 20 : 1L << 30;
            t = t.substring(0, t.length() - 1);
        }
        return Long.parseLong(t) * unit;
    }
}
