# Grafana data source for a railcm monitoring database, read by the SQLite plugin
# frser-sqlite-datasource (docs/dashboards.md). Copy to Grafana's provisioning/datasources/.
# The plugin opens the file read-only (mode=ro) and cannot load extensions: the dashboards read
# only the views, which are core SQL. Reading a WAL database still writes its -shm file (and the
# -wal must exist or be creatable), so Grafana's user needs write access to the database's
# directory, or at least to monitoring.db-wal and monitoring.db-shm, though never to the file.
apiVersion: 1
datasources:
  - name: railcm
    uid: railcm                         # the dashboards name the data source by this uid
    type: frser-sqlite-datasource
    access: proxy
    isDefault: true
    editable: false
    jsonData:
      path: /var/lib/railcm/monitoring.db   # where the database's directory is mounted
      pathPrefix: "file:"
      pathOptions: mode=ro
      attachLimit: 0                    # no ATTACH of other files from a panel's SQL
